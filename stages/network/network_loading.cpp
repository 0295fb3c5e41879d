#include "stages/network/network_loading.h"

#include <cstdio>
#include <stdexcept>
#include <type_traits>

#include "model/weight_storage.h"
#include "model/weights.h"

namespace tistsl::stages {

namespace {

int64_t rows_of(const model::SafetensorsFile& file, const std::string& key,
                const std::string& path) {
  const auto it = file.tensors.find(key);
  if (it == file.tensors.end()) {
    throw std::runtime_error("weights '" + path + "': not a TiS-TSL / IGEV-Stereo file (no " + key +
                             ")");
  }
  return it->second.size(0);
}

// A number in the file's metadata (`fallback` when absent); the whole text must be the number.
template <typename Number>
Number metadata_number(const model::SafetensorsFile& file, const std::string& key, Number fallback,
                       const std::string& path) {
  const auto it = file.metadata.find(key);
  if (it == file.metadata.end()) return fallback;
  std::size_t used = 0;
  try {
    const Number value = std::is_integral_v<Number>
                             ? static_cast<Number>(std::stoll(it->second, &used))
                             : static_cast<Number>(std::stod(it->second, &used));
    if (used == it->second.size()) return value;
  } catch (const std::exception&) {  // not a number, or out of range: the error below
  }
  throw std::runtime_error("weights '" + path + "': metadata " + key + " is not a number: '" +
                           it->second + "'");
}

}  // namespace

model::TisOptions options_from_weights(const model::SafetensorsFile& file,
                                       const std::string& path) {
  model::TisOptions options;
  options.hidden_dims = {rows_of(file, "cnet.outputs16.0.weight", path),
                         rows_of(file, "cnet.outputs08.0.1.weight", path),
                         rows_of(file, "cnet.outputs04.0.1.weight", path)};
  options.n_gru_layers = 0;
  while (
      file.tensors.count("context_zqr_convs." + std::to_string(options.n_gru_layers) + ".weight")) {
    ++options.n_gru_layers;
  }
  options.max_disp = metadata_number(file, "max_disp", options.max_disp, path);
  options.corr_levels = metadata_number(file, "corr_levels", options.corr_levels, path);
  options.corr_radius = metadata_number(file, "corr_radius", options.corr_radius, path);
  options.warm_start = metadata_number(file, "warm_start", options.warm_start, path);
  options.temporal_filter = metadata_number(file, "temporal_filter", options.temporal_filter, path);
  options.temporal_filter_px =
      metadata_number(file, "temporal_filter_px", options.temporal_filter_px, path);
  try {
    options.validate();
  } catch (const std::invalid_argument& error) {
    throw std::runtime_error("weights '" + path + "': " + error.what());
  }
  return options;
}

std::string exact_number_text(double value) {
  char text[32];
  for (const int digits : {6, 15, 17}) {
    std::snprintf(text, sizeof text, "%.*g", digits, value);
    if (std::stod(text) == value) break;
  }
  return text;
}

std::map<std::string, std::string> architecture_metadata(const model::TisOptions& options) {
  const auto exact = exact_number_text;
  return {{"max_disp", std::to_string(options.max_disp)},
          {"corr_levels", std::to_string(options.corr_levels)},
          {"corr_radius", std::to_string(options.corr_radius)},
          {"warm_start", exact(options.warm_start)},
          {"temporal_filter", exact(options.temporal_filter)},
          {"temporal_filter_px", exact(options.temporal_filter_px)}};
}

model::TisOptions options_from_weights(const std::string& path) {
  return options_from_weights(model::read_safetensors(path), path);
}

torch::Device torch_device(const DeviceChoice& device) {
  if (!device.gpu()) return torch::kCPU;
  if (!torch::cuda::is_available()) {
    throw std::invalid_argument("--device " + device_choice_name(device) +
                                ": this LibTorch build has no CUDA or no GPU is visible");
  }
  return device.index < 0
             ? torch::Device(torch::kCUDA)
             : torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(device.index));
}

torch::Device parse_device(const std::string& name) {
  return torch_device(parse_device_choice(name));
}

LoadedNetwork load_network(const std::string& path, const std::string& preset,
                           const torch::Device& device) {
  const model::SafetensorsFile file = model::read_safetensors(path);
  LoadedNetwork loaded;
  loaded.network = model::TisStereo(preset.empty() ? options_from_weights(file, path)
                                                   : model::TisOptions::preset(preset));
  loaded.summary =
      model::load_state(*loaded.network, model::decode_weights(file.tensors, path), path).summary;
  loaded.network->to(device);
  loaded.network->eval();
  return loaded;
}

LoadedNetwork random_network(const std::string& preset, const torch::Device& device) {
  LoadedNetwork loaded;
  loaded.network = model::TisStereo(preset.empty() ? model::TisOptions::official()
                                                   : model::TisOptions::preset(preset));
  loaded.summary = "random weights (seeded): the output is not a real disparity";
  loaded.network->to(device);
  loaded.network->eval();
  return loaded;
}

}  // namespace tistsl::stages
