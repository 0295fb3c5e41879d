#!/usr/bin/python3
"""Tests for tools/convert_igev_checkpoint.py; plain Python, run by ctest.

Usage: convert_igev_checkpoint_test.py CONVERTER [TISTSL_BINARY]

When TISTSL_BINARY exists, the converted fixture checkpoint is also loaded by `tistsl predict`
(the C++ strict loader) and run on the embedded sample pair.
Prints one line per test and a final "N passed, M failed"; exits non-zero when a test fails.
"""

import json
import os
import pathlib
import struct
import subprocess
import sys
import tempfile
import traceback

import torch

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
TISTSL_BINARY = None  # set by main

DTYPES = {
    "F32": torch.float32,
    "I64": torch.int64,
    "I32": torch.int32,
    "I16": torch.int16,
    "I8": torch.int8,
    "U8": torch.uint8,
    "BOOL": torch.bool,
}


def read_safetensors(path):
    """Returns (header dict, {name: raw bytes}) after checking the file's framing."""
    data = pathlib.Path(path).read_bytes()
    (length,) = struct.unpack("<Q", data[:8])
    assert length % 8 == 0, f"header length {length} is not a multiple of 8"
    header = json.loads(data[8:8 + length].decode("utf-8"))
    body = data[8 + length:]
    raw = {}
    end = 0
    for name, entry in header.items():
        if name == "__metadata__":
            continue
        begin, stop = entry["data_offsets"]
        assert begin == end, f"{name}: data not contiguous ({begin} != {end})"
        raw[name] = body[begin:stop]
        end = stop
    assert end == len(body), f"data ends at {end}, file body has {len(body)} bytes"
    return header, raw


def to_tensor(entry, raw):
    dtype = DTYPES[entry["dtype"]]
    if not raw:
        return torch.empty(entry["shape"], dtype=dtype)
    return torch.frombuffer(bytearray(raw), dtype=dtype).reshape(entry["shape"])


def run_converter(converter, *args):
    return subprocess.run([sys.executable, converter, *args], capture_output=True, text=True)


def igev_like_state_dict():
    return {
        "module.cnet.conv1.weight": torch.randn(8, 3, 7, 7),
        "module.cnet.conv1.bias": torch.randn(8),
        "module.cnet.norm1.running_mean": torch.randn(8),
        "module.cnet.norm1.num_batches_tracked": torch.tensor(17, dtype=torch.int64),
        "module.update_block.gru04.convz.weight": torch.randn(4, 6, 3, 3),
        "module.feature.conv_stem.weight": torch.randn(5, 3, dtype=torch.float64),
        "module.feature.half.weight": torch.randn(2, 2).to(torch.float16),
        "module.glue.index": torch.arange(6, dtype=torch.int64).reshape(2, 3),
        "module.glue.scalar": torch.tensor(2.5),
        # A non-contiguous view must be written in logical order.
        "module.glue.transposed": torch.randn(3, 4).t(),
    }


def test_round_trip(converter, work):
    source = igev_like_state_dict()
    pth = os.path.join(work, "igev.pth")
    out = os.path.join(work, "out", "igev.safetensors")
    os.makedirs(os.path.dirname(out))
    torch.save(source, pth)
    result = run_converter(converter, pth, out)
    assert result.returncode == 0, result.stderr
    header, raw = read_safetensors(out)
    assert header["__metadata__"] == {"source": "converted from igev.pth"}, header["__metadata__"]
    names = [name for name in header if name != "__metadata__"]
    expected = sorted(key[len("module."):] for key in source if "num_batches" not in key)
    assert names == expected, names
    for name in names:
        original = source["module." + name]
        entry = header[name]
        want = original.to(torch.float32) if original.is_floating_point() else original
        assert entry["dtype"] == ("F32" if original.is_floating_point() else "I64"), entry
        assert entry["shape"] == list(original.shape), entry
        assert torch.equal(to_tensor(entry, raw[name]), want), name
    assert os.listdir(os.path.dirname(out)) == ["igev.safetensors"], "temporary file left behind"


def test_wrappers_and_plain_keys(converter, work):
    plain = {key[len("module."):]: value for key, value in igev_like_state_dict().items()}
    for label, checkpoint in [("state_dict", {"state_dict": plain, "epoch": 3}),
                              ("model", {"model": igev_like_state_dict()}),
                              ("plain", plain)]:
        pth = os.path.join(work, label + ".pth")
        out = os.path.join(work, label + ".safetensors")
        torch.save(checkpoint, pth)
        result = run_converter(converter, pth, out)
        assert result.returncode == 0, (label, result.stderr)
        header, _ = read_safetensors(out)
        assert "cnet.conv1.weight" in header, label
        assert not any(name.startswith("module.") for name in header), label


def expect_one_error_line(result, expected=None):
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith("error: "), lines[0]
    if expected is not None:
        assert lines[0] == expected, lines[0]


def test_bad_inputs(converter, work):
    out = os.path.join(work, "bad.safetensors")
    not_igev = os.path.join(work, "resnet.pth")
    torch.save({"module.conv1.weight": torch.randn(2, 2)}, not_igev)
    expect_one_error_line(run_converter(converter, not_igev, out),
                          f"error: {not_igev}: not an IGEV-Stereo state_dict "
                          "(missing cnet.conv1.weight)")
    only_cnet = os.path.join(work, "cnet_only.pth")
    torch.save({"cnet.conv1.weight": torch.randn(2, 2)}, only_cnet)
    expect_one_error_line(run_converter(converter, only_cnet, out),
                          f"error: {only_cnet}: not an IGEV-Stereo state_dict "
                          "(missing update_block.gru04.convz.weight)")
    garbage = os.path.join(work, "garbage.pth")
    pathlib.Path(garbage).write_bytes(b"this is not a checkpoint")
    expect_one_error_line(run_converter(converter, garbage, out))
    expect_one_error_line(run_converter(converter, os.path.join(work, "absent.pth"), out))
    a_list = os.path.join(work, "list.pth")
    torch.save([torch.randn(2)], a_list)
    expect_one_error_line(run_converter(converter, a_list, out))
    assert not os.path.exists(out), "output written for a bad input"
    usage = run_converter(converter, garbage)
    assert usage.returncode == 2 and usage.stderr.startswith("usage:"), usage.stderr


def test_unwritable_output(converter, work):
    pth = os.path.join(work, "igev.pth")
    torch.save(igev_like_state_dict(), pth)
    result = run_converter(converter, pth, os.path.join(work, "missing", "out.safetensors"))
    assert result.returncode == 1, (result.returncode, result.stderr)
    assert result.stderr.startswith("error: ") and "Traceback" not in result.stderr, result.stderr


def fixture_weights():
    shared = os.environ.get("TISTSL_SHARED_DIR") or str(REPO_ROOT.parent / "shared")
    path = pathlib.Path(shared) / "fixtures" / "igev_parity" / "weights.safetensors"
    return path if path.is_file() else None


def test_fixture_weights_round_trip(converter, work):
    fixture = fixture_weights()
    if fixture is None:
        return "../shared/fixtures/igev_parity/weights.safetensors is absent"
    header, raw = read_safetensors(fixture)
    state_dict = {"module." + name: to_tensor(header[name], data) for name, data in raw.items()}
    pth = os.path.join(work, "fixture.pth")
    out = os.path.join(work, "fixture.safetensors")
    torch.save({"state_dict": state_dict}, pth)
    result = run_converter(converter, pth, out)
    assert result.returncode == 0, result.stderr
    converted_header, converted_raw = read_safetensors(out)
    assert sorted(converted_raw) == sorted(raw), "key sets differ"
    for name, data in raw.items():
        assert converted_header[name]["dtype"] == header[name]["dtype"], name
        assert converted_header[name]["shape"] == header[name]["shape"], name
        assert converted_raw[name] == data, f"{name}: bytes differ"
    if TISTSL_BINARY and os.path.isfile(TISTSL_BINARY):
        sample = REPO_ROOT / "data" / "sample"
        predict = subprocess.run(
            [TISTSL_BINARY, "predict", "--weights", out, "--left", str(sample / "left.png"),
             "--right", str(sample / "right.png"), "--iters", "1", "--threads", "2",
             "--out", os.path.join(work, "disparity.pfm")],
            capture_output=True, text=True, check=False)
        assert predict.returncode == 0, predict.stdout + predict.stderr
        assert "official IGEV-Stereo checkpoint" in predict.stdout, predict.stdout
    return None


TESTS = [
    test_round_trip,
    test_wrappers_and_plain_keys,
    test_bad_inputs,
    test_unwritable_output,
    test_fixture_weights_round_trip,
]


def main(argv):
    if len(argv) < 2:
        print(f"usage: {argv[0]} CONVERTER [TISTSL_BINARY]", file=sys.stderr)
        return 2
    converter = argv[1]
    global TISTSL_BINARY
    TISTSL_BINARY = argv[2] if len(argv) > 2 else None
    torch.manual_seed(0)
    passed = failed = skipped = 0
    for test in TESTS:
        with tempfile.TemporaryDirectory() as work:
            try:
                skip_reason = test(converter, work)
            except Exception:  # A failed assertion or any crash counts as one failed test.
                failed += 1
                print(f"FAIL {test.__name__}\n{traceback.format_exc()}")
                continue
        if skip_reason:
            skipped += 1
            print(f"SKIP {test.__name__} ({skip_reason})")
        else:
            passed += 1
            print(f"PASS {test.__name__}")
    print(f"{passed} passed, {failed} failed" + (f", {skipped} skipped" if skipped else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
