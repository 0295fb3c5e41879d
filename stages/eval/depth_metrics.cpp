#include "stages/eval/depth_metrics.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "stages/geometry/depth.h"

namespace tistsl::stages {

DepthErrors depth_errors(const cv::Mat& prediction_disparity, const cv::Mat& ground_truth_depth,
                         const DepthOptions& options) {
  require_disparity_map(prediction_disparity, "predicted disparity");
  if (ground_truth_depth.empty() || ground_truth_depth.type() != CV_32FC1 ||
      ground_truth_depth.size() != prediction_disparity.size()) {
    throw std::invalid_argument("ground-truth depth must be CV_32FC1 of the prediction's size " +
                                std::to_string(prediction_disparity.cols) + "x" +
                                std::to_string(prediction_disparity.rows));
  }
  // disparity_to_depth validates f and B and maps unknown disparity to 0.
  const cv::Mat predicted_depth =
      disparity_to_depth(prediction_disparity, options.focal_px, options.baseline);
  std::size_t known = 0, used = 0;
  double sum = 0.0;
  for (int y = 0; y < ground_truth_depth.rows; ++y) {
    const float* z_true = ground_truth_depth.ptr<float>(y);
    const float* z_pred = predicted_depth.ptr<float>(y);
    for (int x = 0; x < ground_truth_depth.cols; ++x) {
      if (!(std::isfinite(z_true[x]) && z_true[x] > 0.0f)) continue;
      ++known;
      if (!(z_pred[x] > 0.0f && std::isfinite(z_pred[x]))) continue;
      sum += std::abs(static_cast<double>(z_pred[x]) - z_true[x]);
      ++used;
    }
  }
  DepthErrors errors;
  errors.coverage = static_cast<double>(known) / static_cast<double>(ground_truth_depth.total());
  if (errors.coverage >= options.min_coverage && used > 0) {
    errors.pixels = used;
    errors.mae = sum / static_cast<double>(used);
  }
  return errors;
}

}  // namespace tistsl::stages
