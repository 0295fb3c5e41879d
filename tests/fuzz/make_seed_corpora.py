#!/usr/bin/env python3
"""Writes the seed corpora of the libFuzzer targets: a few small valid files per format, edge cases
included, one folder per target (OUT/pfm, OUT/flo, OUT/npy, OUT/safetensors, OUT/calibration).

Usage: make_seed_corpora.py OUT        (standard library only; deterministic)
"""
import json
import os
import struct
import sys


def pfm(magic, width, height, scale, values, big_endian=False, header=None):
    order = ">" if big_endian else "<"
    text = header if header is not None else f"{magic}\n{width} {height}\n{scale}\n"
    return text.encode() + struct.pack(f"{order}{len(values)}f", *values)


def pfm_seeds():
    inf, nan = float("inf"), float("nan")
    six = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
    return {
        "gray_little.pfm": pfm("Pf", 3, 2, "-1.0", six),
        "gray_big.pfm": pfm("Pf", 3, 2, "1.0", six, big_endian=True),
        "rgb_little.pfm": pfm("PF", 2, 2, "-1", [float(i) for i in range(12)]),
        "rgb_big.pfm": pfm("PF", 1, 1, "0.5", [1.0, 2.0, 3.0], big_endian=True),
        # Scene Flow writes trailing spaces after each header field.
        "trailing_spaces.pfm": pfm("Pf", 2, 1, "", [1.0, 2.0], header="Pf \n2 1 \n-1.0 \n"),
        # Middlebury 2014 marks unknown disparity with +inf.
        "inf_and_nan.pfm": pfm("Pf", 2, 2, "-1.0", [inf, 1.5, nan, -inf]),
        "crlf_header.pfm": pfm("Pf", 1, 2, "", [7.0, 8.0], header="Pf\r\n1 2\r\n-0.00392\r\n"),
        "one_space_ends_header.pfm": pfm("Pf", 1, 1, "", [9.0], header="Pf 1 1 -1 "),
    }


def flo(width, height, values):
    return struct.pack("<fii", 202021.25, width, height) + struct.pack(f"<{len(values)}f", *values)


def flo_seeds():
    return {
        "small.flo": flo(3, 2, [float(i) - 5.5 for i in range(12)]),
        "unknown.flo": flo(1, 1, [1e10, -1e10]),
        "column.flo": flo(1, 3, [0.25] * 6),
    }


def npy(descr, shape, data, major=1, fortran=False):
    shape_text = "(" + "".join(f"{axis}, " for axis in shape).rstrip(" ")
    shape_text = shape_text.rstrip(",") + ("," if len(shape) == 1 else "") + ")"
    header = f"{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape_text}, }}"
    length_size = 2 if major == 1 else 4
    prefix = 6 + 2 + length_size
    padding = 64 - (prefix + len(header) + 1) % 64
    header += " " * padding + "\n"
    length = struct.pack("<H" if major == 1 else "<I", len(header))
    return b"\x93NUMPY" + bytes([major, 0]) + length + header.encode("latin-1") + data


def npy_seeds():
    return {
        "f4_v1.npy": npy("<f4", (2, 3), struct.pack("<6f", *range(6))),
        "u1_v2.npy": npy("|u1", (4,), bytes([0, 1, 254, 255]), major=2),
        "u1_little.npy": npy("<u1", (2, 2, 1), bytes([1, 2, 3, 4])),
        "i2_v1.npy": npy("<i2", (2, 2), struct.pack("<4h", -1, 2, -3, 4)),
        "f4_fortran.npy": npy("<f4", (2, 2), struct.pack("<4f", 1, 2, 3, 4), fortran=True),
        "u2_v3.npy": npy("<u2", (1, 3), struct.pack("<3H", 0, 256, 65535), major=3),
        "f8_three_axes.npy": npy("<f8", (1, 2, 3), struct.pack("<6d", *range(6))),
        "i4_scalar.npy": npy("<i4", (), struct.pack("<i", 42)),
        "f4_empty.npy": npy("<f4", (0, 5), b""),
        "f4_big_endian.npy": npy(">f4", (2,), struct.pack(">2f", 1, 2)),
        # Python 2's NumPy wrote long axes with an L suffix.
        "python2_long_axes.npy": npy("<i4", ("2L", "1L"), struct.pack("<2i", 5, 6)),
    }


def safetensors(tensors, metadata=None, pad=True):
    header, data = {}, b""
    if metadata:
        header["__metadata__"] = metadata
    for name, dtype, shape, payload in tensors:
        header[name] = {"dtype": dtype, "shape": shape,
                        "data_offsets": [len(data), len(data) + len(payload)]}
        data += payload
    text = json.dumps(header, separators=(",", ":")).encode()
    if pad:
        text += b" " * (-len(text) % 8)
    return struct.pack("<Q", len(text)) + text + data


def safetensors_seeds():
    f32 = struct.pack("<4f", 1, 2, 3, 4)
    return {
        "f32.safetensors": safetensors([("w", "F32", [2, 2], f32)]),
        "mixed.safetensors": safetensors(
            [("a.weight", "F64", [1], struct.pack("<d", 0.5)),
             ("a.bias", "I64", [], struct.pack("<q", -7)),
             ("mask", "BOOL", [3], bytes([0, 1, 1])),
             ("half", "F16", [2], bytes([0, 60, 0, 188])),
             ("bf", "BF16", [1, 1], bytes([128, 63]))],
            metadata={"format": "pt", "step": "12"}),
        "ints.safetensors": safetensors(
            [("i32", "I32", [2], struct.pack("<2i", 1, -1)), ("i16", "I16", [1], b"\x01\x00"),
             ("i8", "I8", [2], b"\xff\x01"), ("u8", "U8", [2, 1], b"\x00\xff")]),
        "empty_tensor.safetensors": safetensors([("empty", "F32", [0, 3], b"")]),
        "unpadded_header.safetensors": safetensors([("w", "F32", [4], f32)], pad=False),
        "no_tensors.safetensors": safetensors([], metadata={"note": "empty"}),
    }


def matrix(name, rows, cols, values, dt="d"):
    data = ", ".join(repr(float(v)) for v in values)
    return (f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: {dt}\n"
            f"   data: [ {data} ]\n")


def calibration(names, distortion=5):
    k = [1000.0, 0.0, 640.0, 0.0, 1000.0, 512.0, 0.0, 0.0, 1.0]
    d = [0.01, -0.02, 0.0, 0.0, 0.001][:distortion]
    r = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    text = "%YAML:1.0\n---\n"
    text += matrix(names[0], 3, 3, k) + matrix("D1", 1, len(d), d)
    text += matrix(names[1], 3, 3, k) + matrix("D2", 1, len(d), d)
    text += matrix("R", 3, 3, r) + matrix("T", 3, 1, [-4.14, 0.0, 0.0])
    return text.encode()


def calibration_seeds():
    return {
        "scared_m1.yaml": calibration(["M1", "M2"]),
        "k1.yaml": calibration(["K1", "K2"], distortion=4),
        "float_matrices.yaml": calibration(["M1", "M2"]).replace(b"dt: d", b"dt: f"),
        "missing_t.yaml": calibration(["M1", "M2"]).split(b"T: ")[0],
    }


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: make_seed_corpora.py OUT")
    corpora = {"pfm": pfm_seeds(), "flo": flo_seeds(), "npy": npy_seeds(),
               "safetensors": safetensors_seeds(), "calibration": calibration_seeds()}
    for folder, files in corpora.items():
        os.makedirs(os.path.join(sys.argv[1], folder), exist_ok=True)
        for name, data in files.items():
            with open(os.path.join(sys.argv[1], folder, name), "wb") as out:
                out.write(data)


if __name__ == "__main__":
    main()
