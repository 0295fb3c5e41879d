#include "stages/post/post_stages.h"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "stages/geometry/depth.h"
#include "stages/io/disparity_color.h"
#include "stages/io/size_text.h"

namespace tistsl::stages {

namespace {

class DepthStage : public PostProcessStage {
 public:
  Concurrency concurrency() const override { return Concurrency::kParallel; }
  void begin(const SequenceInfo& sequence) override { geometry_ = sequence.geometry; }
  FrameResult process(const FrameResult& result) override {
    if (!geometry_) return result;
    FrameResult out = result;
    out.depth = disparity_to_depth(result.disparity, geometry_->focal_px, geometry_->baseline);
    return out;
  }

 private:
  std::optional<StereoGeometry> geometry_;
};

class VisualisationStage : public PostProcessStage {
 public:
  explicit VisualisationStage(const VisualisationOptions& options) : options_(options) {
    validate(options_);
  }
  Concurrency concurrency() const override { return Concurrency::kSerial; }
  void begin(const SequenceInfo&) override {
    range_.reset();
    if (options_.max_disparity > options_.min_disparity) {
      range_ = std::make_pair(options_.min_disparity, options_.max_disparity);
    }
  }
  FrameResult process(const FrameResult& result) override {
    if (!range_) range_ = disparity_range(result.disparity);
    FrameResult out = result;
    out.vis =
        compose_visualisation(result.frame.left, result.disparity, result.confidence, *range_);
    return out;
  }

 private:
  VisualisationOptions options_;
  std::optional<std::pair<float, float>> range_;
};

}  // namespace

std::unique_ptr<PostProcessStage> create_depth_stage() { return std::make_unique<DepthStage>(); }

void validate(const VisualisationOptions& o) {
  const bool unset = o.min_disparity == 0.0f && o.max_disparity == 0.0f;
  if (unset) return;
  if (!std::isfinite(o.min_disparity) || !std::isfinite(o.max_disparity) ||
      o.max_disparity <= o.min_disparity) {
    throw std::invalid_argument("disparity colour range must be finite with max > min, got " +
                                std::to_string(o.min_disparity) + ".." +
                                std::to_string(o.max_disparity));
  }
}

cv::Mat compose_visualisation(const cv::Mat& left_bgr, const cv::Mat& disparity,
                              const cv::Mat& confidence, std::pair<float, float> range) {
  if (left_bgr.type() != CV_8UC3 || disparity.type() != CV_32FC1 ||
      left_bgr.size() != disparity.size() ||
      (!confidence.empty() &&
       (confidence.type() != CV_32FC1 || confidence.size() != disparity.size()))) {
    throw std::invalid_argument(
        "visualisation needs a CV_8UC3 left image and CV_32FC1 disparity (and confidence) of one "
        "size, got " +
        size_text(left_bgr) + ", " + size_text(disparity) + ", " + size_text(confidence));
  }
  std::vector<cv::Mat> panels{left_bgr, colorize_disparity(disparity, range.first, range.second)};
  if (!confidence.empty()) {
    cv::Mat grey, bgr;
    confidence.convertTo(grey, CV_8UC1, 255.0);
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    panels.push_back(bgr);
  }
  cv::Mat out;
  cv::hconcat(panels, out);
  return out;
}

std::unique_ptr<PostProcessStage> create_visualisation_stage(const VisualisationOptions& options) {
  return std::make_unique<VisualisationStage>(options);
}

}  // namespace tistsl::stages
