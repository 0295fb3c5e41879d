#!/usr/bin/python3
"""Probes of how much temporal consistency a model leaves on the table (data/weights/README.md,
"Fourth pilot"). Research tools, not part of the pipeline.

  probe_temporal_headroom.py filter PRED_DIR FLOW_DIR OUT_DIR BETA
      An oracle temporal filter of per-frame disparity PFMs:
          d~_0 = d_0,   d~_t = (1 - BETA) d_t + BETA * d~_{t-1} warped into frame t.
      The warp uses the ground-truth forward flow f_{t-1} (frame t-1 to t, Middlebury .flo)
      inverted to first order: d~_{t-1} is sampled bilinearly at x - f_{t-1}(x). Pixels whose
      sample falls outside the image keep d_t. Evaluating OUT_DIR with `tistsl eval` bounds what
      a temporal fusion that knew the motion could buy over the model's own predictions.

  probe_temporal_headroom.py gate PRED_DIR OUT_DIR WEIGHT SIGMA_PX
      The model's FVP temporal filter (TisOptions::temporal_filter), applied offline: no flow,
      each pixel blended with the previous filtered frame by a weight that falls with their
      difference:  g = WEIGHT * exp(-((d_t - d~_{t-1}) / SIGMA_PX)^2 / 2),
                   d~_t = d_t + g * (d~_{t-1} - d_t).
      Because the filter does not feed back into the network, this applied to FVP output of
      weights without the filter equals FVP output of the same weights with it: a way to choose
      WEIGHT and SIGMA_PX without re-running the network.

  probe_temporal_headroom.py blend IN.safetensors OUT.safetensors ALPHA
      Rewrites each temporal fusion's 1x1 conv_f so that its diagonal reads ALPHA of the
      neighbour's hidden state and 1 - ALPHA of the frame's own: a training-free test of whether
      averaging hidden states across frames helps.
"""
import json
import os
import struct
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import convert_igev_checkpoint as converter  # noqa: E402  (beside this file)


def read_pfm(path):
    with open(path, "rb") as f:
        if f.readline().strip() != b"Pf":
            raise ValueError(f"{path}: not a one-channel PFM")
        width, height = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return np.flipud(data.reshape(height, width)).copy()  # PFM rows run bottom to top


def write_pfm(path, image):
    height, width = image.shape
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1\n" % (width, height))
        f.write(np.flipud(image).astype("<f4").tobytes())


def read_flo(path):
    raw = open(path, "rb").read()
    if raw[:4] != b"PIEH":
        raise ValueError(f"{path}: not a Middlebury .flo file")
    width, height = np.frombuffer(raw[4:12], np.int32)
    return np.frombuffer(raw[12:], np.float32).reshape(height, width, 2)


def sample_bilinear(image, x, y):
    """image at (x, y), and where all four neighbours lie inside the image."""
    height, width = image.shape
    inside = (x >= 0) & (y >= 0) & (x <= width - 1) & (y <= height - 1)
    # The last row and column sample with weight 1 on their own pixel.
    x0 = np.clip(np.floor(x).astype(int), 0, width - 2)
    y0 = np.clip(np.floor(y).astype(int), 0, height - 2)
    fx, fy = x - x0, y - y0
    value = (image[y0, x0] * (1 - fx) * (1 - fy) + image[y0, x0 + 1] * fx * (1 - fy) +
             image[y0 + 1, x0] * (1 - fx) * fy + image[y0 + 1, x0 + 1] * fx * fy)
    return value, inside


def oracle_filter(pred_dir, flow_dir, out_dir, beta):
    os.makedirs(out_dir, exist_ok=True)
    names = sorted(n for n in os.listdir(pred_dir) if n.endswith(".pfm"))
    previous = None
    for index, name in enumerate(names):
        disparity = read_pfm(os.path.join(pred_dir, name))
        if previous is not None:
            flow = read_flo(os.path.join(flow_dir, names[index - 1][:-4] + ".flo"))
            ys, xs = np.mgrid[0:disparity.shape[0], 0:disparity.shape[1]].astype(np.float32)
            warped, inside = sample_bilinear(previous, xs - flow[..., 0], ys - flow[..., 1])
            disparity = np.where(inside, (1 - beta) * disparity + beta * warped, disparity)
            disparity = disparity.astype(np.float32)
        write_pfm(os.path.join(out_dir, name), disparity)
        previous = disparity


def gated_filter(pred_dir, out_dir, weight, sigma):
    if not (0 <= weight <= 1) or not sigma > 0:
        raise ValueError(f"gate: WEIGHT must be in [0, 1] and SIGMA_PX > 0, got {weight}, {sigma}")
    os.makedirs(out_dir, exist_ok=True)
    previous = None
    for name in sorted(n for n in os.listdir(pred_dir) if n.endswith(".pfm")):
        disparity = read_pfm(os.path.join(pred_dir, name))
        if previous is not None:
            difference = previous - disparity
            gate = weight * np.exp(-0.5 * (difference / sigma) ** 2)
            disparity = (disparity + gate * difference).astype(np.float32)
        write_pfm(os.path.join(out_dir, name), disparity)
        previous = disparity


SAFETENSORS_TYPES = {"F32": np.float32, "F16": np.float16, "I8": np.int8, "I64": np.int64}


def read_safetensors(path):
    raw = open(path, "rb").read()
    header_size = struct.unpack("<Q", raw[:8])[0]
    header = json.loads(raw[8:8 + header_size])
    metadata = header.pop("__metadata__", None)
    tensors = {}
    for key, entry in header.items():
        if entry["dtype"] not in SAFETENSORS_TYPES:
            raise ValueError(f"{path}: tensor '{key}' has dtype {entry['dtype']}, not one of "
                             + ", ".join(SAFETENSORS_TYPES))
        begin, end = (8 + header_size + offset for offset in entry["data_offsets"])
        tensors[key] = np.frombuffer(raw[begin:end], SAFETENSORS_TYPES[entry["dtype"]])
        tensors[key] = tensors[key].reshape(entry["shape"]).copy()
    return tensors, metadata


def write_safetensors(path, tensors, metadata):
    """The converter's atomic writer (tools/convert_igev_checkpoint.py), for numpy arrays."""
    converter.write_atomically(
        path, {key: torch.from_numpy(array) for key, array in tensors.items()}, metadata or {})


def blend_fusion(in_path, out_path, alpha):
    tensors, metadata = read_safetensors(in_path)
    keys = [k for k in tensors if k.startswith("fusion.") and k.endswith(".conv_f.weight")]
    if not keys or any(tensors[k].dtype != np.float32 for k in keys):
        raise ValueError(f"{in_path}: no fp32 fusion.*.conv_f.weight (an int8 export?)")
    for key in keys:
        weight = tensors[key]  # [C, 2C, 1, 1]: the frame's own state, then the neighbour's
        channels = weight.shape[0]
        own = np.arange(channels)
        diagonal = weight[own, own, 0, 0].copy()
        weight[own, own, 0, 0] = (1 - alpha) * diagonal
        weight[own, own + channels, 0, 0] += alpha * diagonal
    write_safetensors(out_path, tensors, metadata)


def main(argv):
    if len(argv) == 6 and argv[1] == "filter":
        oracle_filter(argv[2], argv[3], argv[4], float(argv[5]))
    elif len(argv) == 6 and argv[1] == "gate":
        gated_filter(argv[2], argv[3], float(argv[4]), float(argv[5]))
    elif len(argv) == 5 and argv[1] == "blend":
        blend_fusion(argv[2], argv[3], float(argv[4]))
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except (OSError, ValueError, converter.ConversionError) as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(1)
