#!/usr/bin/python3
"""Writes the small synthetic stereo pair in data/sample/ (standard library only).

A smooth, dome-shaped surface (disparity 8..24 px) covered by a multi-scale procedural texture,
seen by a rectified pair: right(x - d, y) = left(x, y). Also writes the exact left disparity as
a PFM. Usage: make_sample_pair.py OUT_DIR
"""
import math
import os
import random
import struct
import sys
import zlib

WIDTH, HEIGHT = 320, 256


def disparity(x, y):
    u, v = (x - WIDTH / 2) / WIDTH, (y - HEIGHT / 2) / HEIGHT
    return 8.0 + 16.0 * math.exp(-6.0 * (u * u + v * v))


def left_disparity(x, y):
    """The surface is parameterised by right-image x; solve x_r + d(x_r) = x for the left view."""
    x_right = x - disparity(x, y)
    for _ in range(20):
        x_right = x - disparity(x_right, y)
    return x - x_right


def make_texture(seed):
    rng = random.Random(seed)
    waves = [(rng.uniform(0.02, 0.3), rng.uniform(0, math.tau), rng.uniform(0, math.tau),
              rng.uniform(0.3, 1.0)) for _ in range(24)]

    def texture(x, y, channel):
        value = 0.0
        for frequency, angle, phase, amplitude in waves:
            along = x * math.cos(angle) + y * math.sin(angle)
            value += amplitude * math.sin(frequency * along + phase + channel)
        return max(0, min(255, int(128 + 18 * value)))
    return texture


def write_png(path, rows):
    raw = b"".join(b"\x00" + bytes(row) for row in rows)
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    header = struct.pack(">IIBBBBB", WIDTH, HEIGHT, 8, 2, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 9))
                + chunk(b"IEND", b""))


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    texture = make_texture(7)
    left, right, truth = [], [], []
    for y in range(HEIGHT):
        left.append([texture(x, y, c) for x in range(WIDTH) for c in range(3)])
        # The right view at x shows the surface point whose left position is x + d.
        right.append([texture(x + disparity(x, y), y, c) for x in range(WIDTH) for c in range(3)])
        truth.append([left_disparity(x, y) for x in range(WIDTH)])
    write_png(os.path.join(out, "left.png"), left)
    write_png(os.path.join(out, "right.png"), right)
    with open(os.path.join(out, "disparity.pfm"), "wb") as f:
        f.write(b"Pf\n%d %d\n-1\n" % (WIDTH, HEIGHT))
        for row in reversed(truth):
            f.write(struct.pack("<%df" % WIDTH, *row))


if __name__ == "__main__":
    main()
