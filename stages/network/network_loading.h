// Building the TiS-TSL network for inference: its architecture from a weights file, the weights
// themselves (the file read once), and the device. The matcher stages and the training run start
// from here.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>

#include "model/safetensors.h"
#include "model/tis_stereo.h"
#include "stages/network/device_choice.h"

namespace tistsl::stages {

// A network on its device, in eval mode, with one line saying where its weights came from
// ("loaded 662 tensors from W", "random weights (seeded): ...").
struct LoadedNetwork {
  model::TisStereo network{nullptr};
  std::string summary;
};

// Reads `path` once: the architecture from its tensor shapes and metadata (or `preset` when not
// empty), then the weights. Throws std::runtime_error naming the file for a file that is not a
// TiS-TSL / IGEV-Stereo checkpoint, and as model::load_weights does for any other mismatch.
LoadedNetwork load_network(const std::string& path, const std::string& preset,
                           const torch::Device& device);

// `preset` (empty = the official one) with LibTorch's seeded initialisation: smoke runs only.
LoadedNetwork random_network(const std::string& preset, const torch::Device& device);

// The architecture a weights file was written for: hidden sizes and GRU levels read from tensor
// shapes, max_disp / corr options from the file's metadata when present (defaults otherwise).
model::TisOptions options_from_weights(const model::SafetensorsFile& file, const std::string& path);
model::TisOptions options_from_weights(const std::string& path);

// The metadata that options_from_weights reads back (max_disp, corr_levels, corr_radius,
// warm_start), for the files that training writes.
std::map<std::string, std::string> architecture_metadata(const model::TisOptions& options);

// A number as text that std::stod reads back exactly, with 6, 15 or 17 significant digits (the
// first that does): for metadata and stage options.
std::string exact_number_text(double value);

// The torch::Device of `device` where this build can use it; throws std::invalid_argument
// "--device cuda: this LibTorch build has no CUDA or no GPU is visible" otherwise.
torch::Device torch_device(const DeviceChoice& device);
// parse_device_choice, then torch_device: for the text that stage options and configs carry.
torch::Device parse_device(const std::string& name);

}  // namespace tistsl::stages
