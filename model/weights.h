// Strict loading and saving of the parameters and buffers of any torch::nn::Module as safetensors.
//
// The state of a module is every parameter and buffer, recursively, under its LibTorch name
// ("cnet.layer1.0.conv1.weight"), except the integer BatchNorm `num_batches_tracked` counters.
// Loading is all-or-nothing: every problem is collected first and reported in one error, and the
// model is changed only when there is none. Two exceptions to "same keys on both sides" make the
// official IGEV-Stereo checkpoints load:
// - temporal fusion: keys under `fusion.` may all be absent (an official checkpoint); they are then
//   left untouched. Some but not all of them is an error.
// - the official `ResidualBlock` registers one BatchNorm as both `X.norm3` and `X.downsample.1`,
//   so its files hold both; a file key with `.norm3.` is accepted as an alias of the model key with
//   `.downsample.1.` (shape checked, not copied), and save_weights writes that alias.
// Not thread-safe with respect to the model: nothing else may use it while it is loaded.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "model/weight_storage.h"

namespace tistsl::model {

// What load_weights / load_state did.
struct LoadReport {
  bool official_checkpoint = false;  // the file had every non-fusion key and no fusion key
  std::string summary;               // one line for the user
};

// Loads `path` (a safetensors file, any WeightStorage: int8 tensors are decoded first) into
// `model`. Every model key must be in the file with the same shape and every file key must be
// used, with the two exceptions above; file keys ending in
// `num_batches_tracked` are ignored. Floating tensors are converted to the dtype of their
// parameter, integer ones must match it. Copies in place (tensor identity and device kept). Throws
// std::runtime_error with one line naming the file and every offending key.
LoadReport load_weights(torch::nn::Module& model, const std::string& path);

// load_weights from tensors already in memory; `source_name` names them in messages.
LoadReport load_state(torch::nn::Module& model, const std::map<std::string, torch::Tensor>& state,
                      const std::string& source_name);

// Writes the state of `model` to `path` (atomically): floating tensors as `storage` says (F32 by
// default; otherwise metadata "weight_storage" records it), others in their dtype, plus the
// official `.norm3.` alias of every key containing `.downsample.1.`.
void save_weights(const torch::nn::Module& model, const std::string& path,
                  const std::map<std::string, std::string>& metadata = {},
                  WeightStorage storage = WeightStorage::kFloat32);

// The state of `model`, in state_dict order (per module: parameters, then buffers; parents before
// children), without aliases. The tensors share memory with the model.
std::vector<std::pair<std::string, torch::Tensor>> named_state(const torch::nn::Module& model);

}  // namespace tistsl::model
