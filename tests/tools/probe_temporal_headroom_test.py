#!/usr/bin/python3
"""Tests of tools/probe_temporal_headroom.py: the oracle filter against a hand-computed motion,
the fusion blend against hand-computed weights, and its refusals."""
import importlib.util
import os
import subprocess
import sys
import tempfile

import numpy as np


def load_probe(path):
    spec = importlib.util.spec_from_file_location("probe", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_flo(path, flow):
    height, width = flow.shape[:2]
    with open(path, "wb") as f:
        f.write(b"PIEH" + np.array([width, height], np.int32).tobytes())
        f.write(flow.astype(np.float32).tobytes())


def test_filter(probe, work):
    # A ramp d0(x) = x that moves 2 px to the right: d1(x) = x - 2, predicted with noise n.
    height, width = 6, 12
    xs = np.tile(np.arange(width, dtype=np.float32), (height, 1))
    noise = np.random.default_rng(0).normal(0, 1, (height, width)).astype(np.float32)
    pred, flow, out = (os.path.join(work, d) for d in ("pred", "flow", "out"))
    for d in (pred, flow):
        os.makedirs(d)
    probe.write_pfm(os.path.join(pred, "frame_000000.pfm"), xs)
    probe.write_pfm(os.path.join(pred, "frame_000001.pfm"), xs - 2 + noise)
    write_flo(os.path.join(flow, "frame_000000.flo"),
              np.stack([np.full((height, width), 2.0), np.zeros((height, width))], -1))
    probe.oracle_filter(pred, flow, out, 0.0)
    assert np.array_equal(probe.read_pfm(os.path.join(out, "frame_000001.pfm")), xs - 2 + noise)
    probe.oracle_filter(pred, flow, out, 0.5)
    assert np.array_equal(probe.read_pfm(os.path.join(out, "frame_000000.pfm")), xs)
    filtered = probe.read_pfm(os.path.join(out, "frame_000001.pfm"))
    # Inside, the warped previous frame is exact, so the noise halves; the two columns whose
    # sample leaves the image keep the prediction.
    assert np.allclose(filtered[:, 2:], (xs - 2 + noise / 2)[:, 2:], atol=1e-5)
    assert np.array_equal(filtered[:, :2], (xs - 2 + noise)[:, :2])


def test_gate(probe, work):
    # Frame 1 differs from frame 0 by 0 px (left third), 1 px (middle) and 10 px (right third).
    pred, out = os.path.join(work, "pred"), os.path.join(work, "out")
    os.makedirs(pred)
    d0 = np.full((2, 6), 5.0, np.float32)
    d1 = d0 + np.array([0, 0, 1, 1, 10, 10], np.float32)
    probe.write_pfm(os.path.join(pred, "frame_000000.pfm"), d0)
    probe.write_pfm(os.path.join(pred, "frame_000001.pfm"), d1)
    probe.gated_filter(pred, out, 0.5, 1.0)
    filtered = probe.read_pfm(os.path.join(out, "frame_000001.pfm"))
    assert np.array_equal(probe.read_pfm(os.path.join(out, "frame_000000.pfm")), d0)
    # g = 0.5 exp(-1/2) at 1 px: 6 - 0.5 * 0.60653 = 5.69673; at 10 px g ~ 1e-22: unchanged.
    assert np.allclose(filtered[0], [5, 5, 5.696735, 5.696735, 15, 15], atol=1e-5), filtered
    try:
        probe.gated_filter(pred, out, 0.5, 0.0)
        raise AssertionError("a zero sigma was accepted")
    except ValueError as error:
        assert "SIGMA_PX > 0" in str(error)


def test_blend(probe, work):
    channels = 2
    weight = np.zeros((channels, 2 * channels, 1, 1), np.float32)
    weight[0, 0, 0, 0], weight[1, 1, 0, 0], weight[0, 1, 0, 0] = 2.0, 4.0, 0.5
    tensors = {"fusion.0.conv_f.weight": weight, "other": np.arange(3, dtype=np.int64)}
    source, target = os.path.join(work, "in.safetensors"), os.path.join(work, "out.safetensors")
    probe.write_safetensors(source, tensors, {"stage": "i2v"})
    probe.blend_fusion(source, target, 0.25)
    blended, metadata = probe.read_safetensors(target)
    expected = weight.copy()
    expected[0, 0, 0, 0], expected[1, 1, 0, 0] = 1.5, 3.0  # 1 - alpha of the own diagonal
    expected[0, 2, 0, 0], expected[1, 3, 0, 0] = 0.5, 1.0  # alpha of it on the neighbour's
    assert np.array_equal(blended["fusion.0.conv_f.weight"], expected)
    assert np.array_equal(blended["other"], tensors["other"])
    assert metadata == {"stage": "i2v"}


def test_refusals(probe, work):
    no_fusion = os.path.join(work, "no_fusion.safetensors")
    probe.write_safetensors(no_fusion, {"x": np.zeros(2, np.float32)}, None)
    result = subprocess.run([sys.executable, probe.__file__, "blend", no_fusion,
                             os.path.join(work, "o.safetensors"), "0.5"],
                            capture_output=True, text=True)
    assert result.returncode == 1
    assert result.stderr.strip() == f"error: {no_fusion}: no fp32 fusion.*.conv_f.weight " \
                                    "(an int8 export?)", result.stderr
    assert not os.path.exists(os.path.join(work, "o.safetensors"))
    missing = os.path.join(work, "missing")
    result = subprocess.run([sys.executable, probe.__file__, "filter", missing, missing,
                             os.path.join(work, "f"), "0.5"], capture_output=True, text=True)
    assert result.returncode == 1 and result.stderr.startswith("error: "), result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def main(argv):
    probe = load_probe(argv[1])
    failed = 0
    for test in (test_filter, test_gate, test_blend, test_refusals):
        with tempfile.TemporaryDirectory() as work:
            try:
                test(probe, work)
                print(f"PASS {test.__name__}")
            except Exception:  # A failed assertion or any crash counts as one failed test.
                failed += 1
                import traceback
                print(f"FAIL {test.__name__}\n{traceback.format_exc()}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
