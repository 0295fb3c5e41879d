// The TiS-TSL network as a matcher stage: owns the model, its weights and its device, and turns
// rectified stereo pairs of any size into full-resolution disparity.
#pragma once

#include <torch/torch.h>

#include <opencv2/core.hpp>
#include <string>

#include "model/tis_stereo.h"
#include "stages/precision.h"

namespace tistsl::stages {

struct TisMatcherOptions {
  std::string weights;             // safetensors file; empty only with random_weights
  bool random_weights = false;     // smoke runs without a checkpoint (output is meaningless)
  std::string preset = "";         // architecture; empty = inferred from the weights file
  int64_t iters = 12;              // GRU iterations at inference (paper: 12)
  std::string device = "cpu";      // "cpu" or "cuda" / "cuda:N"
  std::string precision = "fp32";  // fp32 | bf16 | auto (stages/precision.h)
};

// Validates options on construction (one-line std::invalid_argument / std::runtime_error naming
// the input and the rule). match() runs at inference under torch::InferenceMode: pads the pair as
// the official evaluation does (replicate, multiple of 32, split evenly), runs the last
// iteration only and crops back. Not thread-safe: one match at a time per instance.
class TisMatcher {
 public:
  explicit TisMatcher(const TisMatcherOptions& options);

  // BGR uint8 rectified pair of equal size -> CV_32FC1 disparity of the left image, in pixels.
  cv::Mat match(const cv::Mat& left_bgr, const cv::Mat& right_bgr);

  // How the weights were obtained, one line ("loaded 662 tensors from W", ...).
  const std::string& weights_summary() const { return weights_summary_; }
  const model::TisOptions& model_options() const { return network_->options(); }
  const torch::Device& device() const { return device_; }
  Precision precision() const { return precision_; }

 private:
  TisMatcherOptions options_;
  torch::Device device_;
  Precision precision_;
  model::TisStereo network_{nullptr};
  std::string weights_summary_;
};

// The architecture a weights file was written for: hidden sizes and GRU levels read from tensor
// shapes, max_disp / corr options from the file's metadata when present (defaults otherwise).
model::TisOptions options_from_weights(const std::string& path);

// "cpu", "cuda", "cuda:N" -> a device this build can use; throws std::invalid_argument otherwise.
torch::Device parse_device(const std::string& name);

}  // namespace tistsl::stages
