#!/usr/bin/python3
"""Tests of tools/probe_teacher_crop.py: tiles cut both views at the same place and cover the
frame, stitching undoes the cut, and the band/rest EPE of hand-made predictions."""
import importlib.util
import os
import sys
import tempfile

import numpy as np
from PIL import Image


def load_probe(path):
    sys.path.insert(0, os.path.dirname(path))
    spec = importlib.util.spec_from_file_location("probe", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_tiles_cover_the_frame(probe, work):
    height, width = 10, 13  # not divisible: the last row and column take the remainder
    rng = np.random.default_rng(1)
    video, out = os.path.join(work, "video"), os.path.join(work, "tiles")
    frames = {}
    for view in ("left", "right"):
        os.makedirs(os.path.join(video, view))
        frames[view] = rng.integers(0, 256, (height, width, 3), dtype=np.uint8)
        Image.fromarray(frames[view]).save(os.path.join(video, view, "frame_000000.png"))
    probe.write_tiles(video, out, 2, 3)
    for view in ("left", "right"):
        names = sorted(os.listdir(os.path.join(out, view)))
        assert len(names) == 6, names
        rebuilt = np.zeros_like(frames[view])
        for i, j, x0, x1, y0, y1 in probe.tile_bounds(width, height, 2, 3):
            tile = np.asarray(Image.open(os.path.join(out, view, f"frame_000000_r{i}c{j}.png")))
            rebuilt[y0:y1, x0:x1] = tile
        assert np.array_equal(rebuilt, frames[view]), view
    assert list(probe.tile_bounds(13, 10, 2, 3))[-1] == (2, 1, 6, 13, 6, 10)
    try:
        list(probe.tile_bounds(3, 10, 4, 1))
        raise AssertionError("4 columns of a 3-px frame were accepted")
    except ValueError as error:
        assert "cannot cut 3x10 into 4x1" in str(error)


def test_compare_band_and_rest(probe, work):
    height, width, band = 4, 8, 1  # 2x1 tiles of 4 columns: band columns 0 and 4
    video, full, tiles = (os.path.join(work, d) for d in ("v", "full", "tiles"))
    for d in (os.path.join(video, "disparity"), full, tiles):
        os.makedirs(d)
    truth = np.full((height, width), 10.0, np.float32)
    truth[0, 7] = 0.0  # invalid: counted nowhere
    from probe_temporal_headroom import write_pfm  # noqa: E402  (load_probe put it on the path)
    write_pfm(os.path.join(video, "disparity", "frame_000000.pfm"), truth)
    write_pfm(os.path.join(full, "frame_000000.pfm"), truth + 1.0)  # 1 px everywhere
    stitched = truth.copy()
    stitched[:, [0, 4]] += 6.0  # 6 px in the band, exact elsewhere
    for i, j, x0, x1, y0, y1 in probe.tile_bounds(width, height, 2, 1):
        write_pfm(os.path.join(tiles, f"frame_000000_r{i}c{j}.pfm"), stitched[y0:y1, x0:x1])
    epe = probe.compare(video, full, tiles, 2, 1, band)
    assert epe["pixels_band"] == 8 and epe["pixels_rest"] == 23, epe
    assert abs(epe["full_band_epe_px"] - 1.0) < 1e-6 and abs(epe["full_rest_epe_px"] - 1.0) < 1e-6
    assert abs(epe["tile_band_epe_px"] - 6.0) < 1e-6 and epe["tile_rest_epe_px"] == 0.0, epe


def main():
    probe = load_probe(sys.argv[1])
    with tempfile.TemporaryDirectory() as work:
        os.makedirs(os.path.join(work, "a"))
        os.makedirs(os.path.join(work, "b"))
        test_tiles_cover_the_frame(probe, os.path.join(work, "a"))
        test_compare_band_and_rest(probe, os.path.join(work, "b"))
    print("probe_teacher_crop: all tests passed")


if __name__ == "__main__":
    main()
