#include "stages/tis_matcher.h"

#include <stdexcept>

#include "model/safetensors.h"
#include "model/weights.h"
#include "stages/image_tensor.h"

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

int64_t metadata_int(const model::SafetensorsFile& file, const std::string& key, int64_t fallback) {
  const auto it = file.metadata.find(key);
  return it == file.metadata.end() ? fallback : std::stoll(it->second);
}

}  // namespace

model::TisOptions options_from_weights(const std::string& path) {
  const model::SafetensorsFile file = model::read_safetensors(path);
  model::TisOptions options;
  options.hidden_dims = {rows_of(file, "cnet.outputs16.0.weight", path),
                         rows_of(file, "cnet.outputs08.0.1.weight", path),
                         rows_of(file, "cnet.outputs04.0.1.weight", path)};
  options.n_gru_layers = 0;
  while (
      file.tensors.count("context_zqr_convs." + std::to_string(options.n_gru_layers) + ".weight")) {
    ++options.n_gru_layers;
  }
  options.max_disp = metadata_int(file, "max_disp", options.max_disp);
  options.corr_levels = metadata_int(file, "corr_levels", options.corr_levels);
  options.corr_radius = metadata_int(file, "corr_radius", options.corr_radius);
  options.validate();
  return options;
}

torch::Device parse_device(const std::string& name) {
  if (name == "cpu") return torch::kCPU;
  if (name.rfind("cuda", 0) == 0) {
    if (!torch::cuda::is_available()) {
      throw std::invalid_argument("--device " + name +
                                  ": this LibTorch build has no CUDA or no GPU is visible");
    }
    return torch::Device(name);
  }
  throw std::invalid_argument("--device must be cpu, cuda or cuda:N, got '" + name + "'");
}

TisMatcher::TisMatcher(const TisMatcherOptions& options)
    : options_(options),
      device_(parse_device(options.device)),
      precision_(parse_precision(options.precision, device_)) {
  if (options.iters < 1) {
    throw std::invalid_argument("--iters must be >= 1, got " + std::to_string(options.iters));
  }
  if (options.weights.empty() && !options.random_weights) {
    throw std::invalid_argument("no weights given: pass --weights FILE (or --random-weights)");
  }
  model::TisOptions architecture =
      !options.preset.empty()   ? model::TisOptions::preset(options.preset)
      : options.weights.empty() ? model::TisOptions::official()
                                : options_from_weights(options.weights);
  network_ = model::TisStereo(architecture);
  if (options.weights.empty()) {
    weights_summary_ = "random weights (seeded): the output is not a real disparity";
  } else {
    weights_summary_ = model::load_weights(*network_, options.weights).summary;
  }
  network_->to(device_);
  network_->eval();
}

cv::Mat TisMatcher::match(const cv::Mat& left_bgr, const cv::Mat& right_bgr) {
  if (left_bgr.size() != right_bgr.size()) {
    throw std::invalid_argument(
        "left and right images differ in size: " + std::to_string(left_bgr.cols) + "x" +
        std::to_string(left_bgr.rows) + " vs " + std::to_string(right_bgr.cols) + "x" +
        std::to_string(right_bgr.rows));
  }
  c10::InferenceMode inference;
  const PrecisionScope scope(precision_, device_);
  const Padder padder(left_bgr.rows, left_bgr.cols, 32);
  const torch::Tensor left = padder.pad(image_to_tensor(left_bgr).to(device_));
  const torch::Tensor right = padder.pad(image_to_tensor(right_bgr).to(device_));
  const model::Prediction prediction =
      network_->forward(left, right, options_.iters, model::Outputs::kInference);
  return disparity_to_mat(padder.unpad(prediction.final()));
}

}  // namespace tistsl::stages
