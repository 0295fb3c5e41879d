#!/usr/bin/python3
"""How much a teacher loses by predicting a training crop instead of the whole frame
(data/weights/README.md, "Sixth pilot"; the reason for `tistsl train --full-frame-teacher`).
A research tool, not part of the pipeline.

  probe_teacher_crop.py tiles VIDEO OUT COLS ROWS
      Cuts every left/right frame of VIDEO into COLS x ROWS tiles, the way a training crop cuts
      a frame: OUT/left/frame_<t>_r<i>c<j>.png (and right), each tile cut from both views at the
      same place. `tistsl infer OUT --mode ip` then predicts each tile as the teacher predicts a
      crop: without the columns left of it, where the right view's matches of its left band lie.

  probe_teacher_crop.py compare VIDEO FULL_PRED TILE_PRED COLS ROWS BAND
      Stitches TILE_PRED's tile PFMs back into frames and compares them with FULL_PRED (the same
      weights on the whole frames) against VIDEO's ground truth on the same pixels: EPE in each
      tile's left BAND columns and in the rest. Prints one JSON object.
"""
import json
import os
import sys

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from probe_temporal_headroom import read_pfm  # noqa: E402  (beside this file)


def tile_bounds(width, height, cols, rows):
    """(row, col, x0, x1, y0, y1) of each tile; the last row and column take the remainder."""
    if cols < 1 or rows < 1 or width < cols or height < rows:
        raise ValueError(f"cannot cut {width}x{height} into {cols}x{rows} tiles")
    tile_w, tile_h = width // cols, height // rows
    for i in range(rows):
        for j in range(cols):
            x1 = width if j == cols - 1 else (j + 1) * tile_w
            y1 = height if i == rows - 1 else (i + 1) * tile_h
            yield i, j, j * tile_w, x1, i * tile_h, y1


def tile_name(stem, i, j):
    return f"{stem}_r{i}c{j}"


def frame_stems(directory, suffix):
    return sorted(n[: -len(suffix)] for n in os.listdir(directory) if n.endswith(suffix))


def write_tiles(video, out, cols, rows):
    count = 0
    for view in ("left", "right"):
        os.makedirs(os.path.join(out, view), exist_ok=True)
        for stem in frame_stems(os.path.join(video, view), ".png"):
            image = np.asarray(Image.open(os.path.join(video, view, stem + ".png")))
            height, width = image.shape[:2]
            for i, j, x0, x1, y0, y1 in tile_bounds(width, height, cols, rows):
                tile = Image.fromarray(np.ascontiguousarray(image[y0:y1, x0:x1]))
                tile.save(os.path.join(out, view, tile_name(stem, i, j) + ".png"))
                count += 1
    print(f"{count} tiles written to {out}")


def band_masks(width, height, cols, rows, band):
    """Boolean [H,W]: True in each tile's leftmost `band` columns."""
    left_band = np.zeros((height, width), bool)
    for _, _, x0, x1, y0, y1 in tile_bounds(width, height, cols, rows):
        left_band[y0:y1, x0 : min(x0 + band, x1)] = True
    return left_band


def stitch(tile_pred, stem, width, height, cols, rows):
    frame = np.zeros((height, width), np.float32)
    for i, j, x0, x1, y0, y1 in tile_bounds(width, height, cols, rows):
        tile = read_pfm(os.path.join(tile_pred, tile_name(stem, i, j) + ".pfm"))
        if tile.shape != (y1 - y0, x1 - x0):
            raise ValueError(f"{tile_pred}: tile {tile_name(stem, i, j)} is {tile.shape}")
        frame[y0:y1, x0:x1] = tile
    return frame


def compare(video, full_pred, tile_pred, cols, rows, band):
    sums = {k: [0.0, 0] for k in ("full_band", "tile_band", "full_rest", "tile_rest")}
    for stem in frame_stems(os.path.join(video, "disparity"), ".pfm"):
        truth = read_pfm(os.path.join(video, "disparity", stem + ".pfm"))
        height, width = truth.shape
        valid = np.isfinite(truth) & (truth > 0)
        in_band = band_masks(width, height, cols, rows, band)
        full = read_pfm(os.path.join(full_pred, stem + ".pfm"))
        tiles = stitch(tile_pred, stem, width, height, cols, rows)
        for name, pred in (("full", full), ("tile", tiles)):
            error = np.abs(pred - truth)
            for part, mask in (("band", valid & in_band), ("rest", valid & ~in_band)):
                sums[f"{name}_{part}"][0] += float(error[mask].sum())
                sums[f"{name}_{part}"][1] += int(mask.sum())
    epe = {f"{k}_epe_px": (s / n if n else None) for k, (s, n) in sums.items()}
    epe["pixels_band"], epe["pixels_rest"] = sums["full_band"][1], sums["full_rest"][1]
    print(json.dumps(epe, sort_keys=True))
    return epe


def main(argv):
    if len(argv) == 6 and argv[1] == "tiles":
        write_tiles(argv[2], argv[3], int(argv[4]), int(argv[5]))
    elif len(argv) == 8 and argv[1] == "compare":
        compare(argv[2], argv[3], argv[4], int(argv[5]), int(argv[6]), int(argv[7]))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
