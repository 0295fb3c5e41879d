// Reading and writing safetensors files: an 8-byte little-endian header length N, N bytes of JSON
// ({"name": {"dtype", "shape", "data_offsets": [begin, end]}, ..., "__metadata__": {k: v}}), then
// the raw little-endian data buffer that the offsets index.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tistsl::model {

// The contents of one safetensors file.
struct SafetensorsFile {
  std::map<std::string, torch::Tensor> tensors;  // CPU, contiguous, each owning its memory
  std::map<std::string, std::string> metadata;   // the optional "__metadata__" entry
};

// Reads every tensor of `path`. Supported dtypes: F64 F32 F16 BF16 I64 I32 I16 I8 U8 BOOL.
// Every malformed input (truncated file, bad header, unknown dtype, offsets that disagree with the
// shape or leave the data buffer) throws std::runtime_error with one line naming the file and the
// rule; nothing is read outside the file.
SafetensorsFile read_safetensors(const std::string& path);

// The same as read_safetensors on the bytes of a safetensors file held in memory; `name` (the
// file's path or any label) names the input in the errors, which are read_safetensors's.
SafetensorsFile parse_safetensors(std::string_view bytes, const std::string& name);

// Writes `tensors` (converted to CPU contiguous; names unique, not "__metadata__") and `metadata`
// to `path` atomically: to `path` + ".tmp-<pid>", then renamed over `path`. Data is laid out
// without gaps, widest dtype first, so that every tensor is aligned to its element size; the
// header is padded with spaces to a multiple of 8 bytes. Throws std::invalid_argument for bad
// names or unsupported dtypes and std::runtime_error when the file cannot be written.
void write_safetensors(const std::string& path,
                       const std::vector<std::pair<std::string, torch::Tensor>>& tensors,
                       const std::map<std::string, std::string>& metadata = {});

}  // namespace tistsl::model
