#!/usr/bin/python3
"""Converts an official IGEV-Stereo checkpoint (.pth) to a safetensors file for tistsl.

Usage: convert_igev_checkpoint.py IN.pth OUT.safetensors

Runs with Debian's python3-torch and the standard library only (the safetensors format is written
here). The input may be a raw state_dict or a dict holding it under 'state_dict' or 'model'; it is
loaded with weights_only=True, so a pickle cannot run code. The output holds every tensor under its
key without the 'module.' prefix (DataParallel), sorted, floating tensors as contiguous float32,
`num_batches_tracked` counters dropped, metadata {"source": "converted from IN.pth"}. It is written
under a temporary name and renamed into place.

Exit status: 0 on success; 2 for a usage error or an input that cannot be read or is not an
IGEV-Stereo state_dict; 1 when the output cannot be written. Errors are one `error:` line on stderr.
"""

import ctypes
import json
import os
import struct
import sys
import tempfile

import torch

# Keys that every IGEV-Stereo state_dict holds: the context network's stem and the finest GRU.
REQUIRED_KEYS = ("cnet.conv1.weight", "update_block.gru04.convz.weight")

DTYPE_NAMES = {
    torch.float32: "F32",
    torch.int64: "I64",
    torch.int32: "I32",
    torch.int16: "I16",
    torch.int8: "I8",
    torch.uint8: "U8",
    torch.bool: "BOOL",
}


class ConversionError(Exception):
    """An input or output problem, reported as one line; `status` is the exit status."""

    def __init__(self, message, status=2):
        super().__init__(message)
        self.status = status


def describe(error):
    """One line for an exception from torch.load, whose messages can span many lines."""
    if isinstance(error, OSError) and error.strerror:
        return error.strerror
    lines = str(error).strip().splitlines()
    return type(error).__name__ + (": " + lines[0] if lines else "")


def load_state_dict(path):
    try:
        loaded = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch.load raises many types; each is one unreadable input.
        raise ConversionError(f"{path}: cannot read checkpoint ({describe(error)})") from None
    if isinstance(loaded, dict):
        for wrapper in ("state_dict", "model"):
            if isinstance(loaded.get(wrapper), dict):
                return loaded[wrapper]
        return loaded
    raise ConversionError(f"{path}: checkpoint holds a {type(loaded).__name__}, not a state_dict")


def strip_module_prefix(path, key):
    if not isinstance(key, str):
        raise ConversionError(f"{path}: state_dict key {key!r} is not a string")
    return key[len("module."):] if key.startswith("module.") else key


def normalise(path, state_dict):
    """Strips 'module.', drops batch-norm counters, makes floats float32; returns a sorted dict."""
    names = {key: strip_module_prefix(path, key) for key in state_dict}
    for required in REQUIRED_KEYS:
        if required not in names.values():
            raise ConversionError(f"{path}: not an IGEV-Stereo state_dict (missing {required})")
    tensors = {}
    for key, value in state_dict.items():
        name = names[key]
        if name.endswith("num_batches_tracked"):
            continue
        if not isinstance(value, torch.Tensor):
            kind = type(value).__name__
            raise ConversionError(f"{path}: entry '{key}' is a {kind}, not a tensor")
        if name in tensors:
            raise ConversionError(f"{path}: key '{name}' appears with and without 'module.'")
        if value.is_floating_point():
            value = value.to(torch.float32)
        if value.dtype not in DTYPE_NAMES:
            raise ConversionError(f"{path}: entry '{key}' has unsupported dtype {value.dtype}")
        tensors[name] = value.contiguous()
    return dict(sorted(tensors.items()))


def tensor_bytes(tensor):
    size = tensor.numel() * tensor.element_size()
    return ctypes.string_at(tensor.data_ptr(), size) if size else b""


def safetensors_header(tensors, metadata):
    header = {"__metadata__": metadata}
    offset = 0
    for name, tensor in tensors.items():
        size = tensor.numel() * tensor.element_size()
        header[name] = {
            "dtype": DTYPE_NAMES[tensor.dtype],
            "shape": list(tensor.shape),
            "data_offsets": [offset, offset + size],
        }
        offset += size
    encoded = json.dumps(header, separators=(",", ":")).encode("utf-8")
    # The format lets the header be padded with spaces; 8-byte alignment keeps the data aligned.
    encoded += b" " * (-len(encoded) % 8)
    return struct.pack("<Q", len(encoded)) + encoded


def write_atomically(path, tensors, metadata):
    directory = os.path.dirname(os.path.abspath(path))
    prefix = "." + os.path.basename(path) + ".tmp-"
    try:
        handle, temp = tempfile.mkstemp(prefix=prefix, dir=directory)
    except OSError as error:
        raise ConversionError(f"{path}: cannot write output ({error.strerror})", status=1) from None
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(safetensors_header(tensors, metadata))
            for tensor in tensors.values():
                out.write(tensor_bytes(tensor))
            out.flush()
            os.fsync(out.fileno())
        os.chmod(temp, 0o644)
        os.replace(temp, path)
    except OSError as error:
        if os.path.exists(temp):
            os.unlink(temp)
        raise ConversionError(f"{path}: cannot write output ({error.strerror})", status=1) from None


def convert(in_path, out_path):
    tensors = normalise(in_path, load_state_dict(in_path))
    metadata = {"source": "converted from " + os.path.basename(in_path)}
    write_atomically(out_path, tensors, metadata)
    return len(tensors)


def main(argv):
    if len(argv) != 3:
        print(f"usage: {os.path.basename(argv[0])} IN.pth OUT.safetensors", file=sys.stderr)
        return 2
    if sys.byteorder != "little":
        print("error: safetensors data is little-endian; run this on a little-endian host",
              file=sys.stderr)
        return 1
    try:
        count = convert(argv[1], argv[2])
    except ConversionError as error:
        print(f"error: {error}", file=sys.stderr)
        return error.status
    print(f"wrote {count} tensors to {argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
