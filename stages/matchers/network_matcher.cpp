#include "stages/matchers/network_matcher.h"

#include <torch/torch.h>

#include <cstdio>
#include <stdexcept>
#include <utility>

#include "stages/matchers/network_matcher_model.h"
#include "stages/network/image_tensor.h"
#include "stages/network/network_loading.h"
#include "stages/network/precision.h"

namespace tistsl::stages {

namespace {

class NetworkMatcher : public MatcherStage {
 public:
  NetworkMatcher(model::TisStereo network, const NetworkMatcherOptions& options,
                 std::string summary)
      : network_(std::move(network)),
        options_(options),
        device_(torch_device(options.device)),
        precision_(resolve_precision(options.precision, device_)),
        summary_(std::move(summary)) {
    if (options.iters < 1) {
      throw std::invalid_argument("--iters must be >= 1, got " + std::to_string(options.iters));
    }
    network_->eval();
  }

  Concurrency concurrency() const override { return Concurrency::kSerial; }
  bool temporal() const override { return options_.temporal; }
  void begin(const SequenceInfo&) override { reset(); }
  void reset() override { state_ = model::TemporalState{}; }
  std::string summary() const override { return summary_; }

  cv::Mat process(const StereoFrame& frame) override {
    if (frame.left.size() != frame.right.size()) {
      throw std::invalid_argument(
          "frame '" + frame.name + "': left and right differ in size (" +
          std::to_string(frame.left.cols) + "x" + std::to_string(frame.left.rows) + " vs " +
          std::to_string(frame.right.cols) + "x" + std::to_string(frame.right.rows) + ")");
    }
    c10::InferenceMode inference;
    const PrecisionScope scope(precision_, device_);
    const Padder padder(frame.left.rows, frame.left.cols, 32);
    const torch::Tensor left = padder.pad(image_to_tensor(frame.left).to(device_));
    const torch::Tensor right = padder.pad(image_to_tensor(frame.right).to(device_));
    if (!options_.temporal) {
      return disparity_to_mat(padder.unpad(network_->forward(left, right, options_.iters).final()));
    }
    model::FramePrediction prediction =
        network_->forward_frame(left, right, std::move(state_), options_.iters);
    state_ = std::move(prediction.state);
    return disparity_to_mat(padder.unpad(prediction.prediction.final()));
  }

 private:
  model::TisStereo network_;
  NetworkMatcherOptions options_;
  torch::Device device_;
  Precision precision_;
  std::string summary_;
  model::TemporalState state_;
};

}  // namespace

NetworkMatcherOptions network_matcher_options_from(const StageOptions& s) {
  NetworkMatcherOptions o;
  o.weights = s.get("weights");
  o.random_weights = s.get_bool("random_weights", false);
  o.preset = s.get("preset");
  o.iters = s.get_int("iters", o.iters);
  if (s.contains("device")) {
    o.device = parse_device_choice(s.get("device"), "stage option 'device'");
  }
  if (s.contains("precision")) {
    o.precision = parse_precision_choice(s.get("precision"), "stage option 'precision'");
  }
  o.temporal =
      parse_inference_mode(s.get("mode", "fvp"), "stage option 'mode'") != InferenceMode::kImage;
  o.temporal_filter = s.get_double("temporal_filter", o.temporal_filter);
  o.temporal_filter_px = s.get_double("temporal_filter_px", o.temporal_filter_px);
  return o;
}

std::unique_ptr<MatcherStage> create_network_matcher(model::TisStereo network,
                                                     const NetworkMatcherOptions& options,
                                                     const std::string& summary) {
  return std::make_unique<NetworkMatcher>(std::move(network), options, summary);
}

std::unique_ptr<MatcherStage> create_network_matcher(const NetworkMatcherOptions& o) {
  const torch::Device device = torch_device(o.device);  // fail before loading anything
  if (o.weights.empty() && !o.random_weights) {
    throw std::invalid_argument("no weights given: pass --weights FILE (or --random-weights)");
  }
  LoadedNetwork loaded = o.weights.empty() ? random_network(o.preset, device)
                                           : load_network(o.weights, o.preset, device);
  // The matcher owns this network and only runs it: the faster layout (model/tis_stereo.h).
  loaded.network->set_channels_last(true);
  if (o.temporal_filter != -1 || o.temporal_filter_px != -1) {
    const model::TisOptions& own = loaded.network->options();
    const double weight = o.temporal_filter != -1 ? o.temporal_filter : own.temporal_filter;
    const double sigma = o.temporal_filter_px != -1 ? o.temporal_filter_px : own.temporal_filter_px;
    loaded.network->set_temporal_filter(weight, sigma);  // validates: one line naming the rule
    char text[96];
    std::snprintf(text, sizeof text, "; temporal filter %g, %g px (requested)", weight, sigma);
    loaded.summary += text;
  }
  return create_network_matcher(std::move(loaded.network), o, loaded.summary);
}

}  // namespace tistsl::stages
