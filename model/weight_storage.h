// How weight files store floating tensors: float32 (exact), float16 (half the size) or int8 with
// one float32 scale per output channel (a quarter of the size; the embedded checkpoint uses it to
// stay small enough to commit).
//
// int8 rule: a floating tensor with at least 2 dimensions and at least kMinQuantizedElements
// elements (convolution and linear weights) is stored as `KEY` (I8) plus `KEY::scale` (F32, one
// value per index of dimension 0): value = int8 * scale, scale = max|w| / 127 over that output
// channel (1 for an all-zero channel), so each element is off by at most scale / 2. Every other
// floating tensor (biases, normalisation parameters and statistics) stays float32. LibTorch names
// never contain "::", so a scale key cannot collide with a model key.
//
// Stateless functions, thread-safe.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>

namespace tistsl::model {

enum class WeightStorage { kFloat32, kFloat16, kInt8 };

constexpr int64_t kMinQuantizedElements = 256;
constexpr const char* kScaleSuffix = "::scale";

// "f32" | "f16" | "int8"; throws std::invalid_argument naming the accepted values otherwise.
WeightStorage parse_weight_storage(const std::string& name);
std::string weight_storage_name(WeightStorage storage);

// The file form of float32 model state under `storage` (integer tensors unchanged).
std::map<std::string, torch::Tensor> encode_weights(
    const std::map<std::string, torch::Tensor>& state, WeightStorage storage);

// The inverse for loading: every `KEY` + `KEY::scale` pair becomes one float32 tensor; other
// tensors pass through unchanged (load_state converts their floating dtype). Throws
// std::runtime_error("weights 'SOURCE': ...") for a scale without its I8 tensor, an I8 tensor
// paired with a scale whose shape is not [dim 0], or a non-float32 scale.
std::map<std::string, torch::Tensor> decode_weights(
    const std::map<std::string, torch::Tensor>& file, const std::string& source_name);

// Rewrites the weight file `in` as `out` (atomically) under `storage`, decoding `in` first (any
// storage) and keeping its metadata, with "weight_storage" set and each entry of `set_metadata`
// written over it (e.g. an inference option such as "temporal_filter"). Throws as
// read_safetensors and decode_weights do.
void convert_weight_file(const std::string& in, const std::string& out, WeightStorage storage,
                         const std::map<std::string, std::string>& set_metadata = {});

// Weight-space blending (as in WiSE-FT, Wortsman et al., CVPR 2022): (1 - weight) * a + weight * b
// for every floating tensor, a's for every integer tensor. `a` and `b` must hold the same keys
// with the same shapes; throws std::runtime_error("weights 'B_NAME': ...") naming the first
// difference, std::invalid_argument for a weight outside [0, 1].
std::map<std::string, torch::Tensor> blend_weights(const std::map<std::string, torch::Tensor>& a,
                                                   const std::map<std::string, torch::Tensor>& b,
                                                   double weight, const std::string& b_name);

// convert_weight_file with `in` blended toward `other` first: `in`'s metadata, plus
// "blended_with" (other's file name) and "blend_weight", then `set_metadata`.
void blend_weight_files(const std::string& in, const std::string& other, double weight,
                        const std::string& out, WeightStorage storage,
                        const std::map<std::string, std::string>& set_metadata = {});

}  // namespace tistsl::model
