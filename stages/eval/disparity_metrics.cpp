#include "stages/eval/disparity_metrics.h"

#include <cmath>
#include <stdexcept>

#include "stages/eval/keyed_fields.h"

namespace tistsl::stages {

namespace {

std::string describe(const cv::Mat& map) {
  if (map.empty()) return "an empty map";
  return cv::typeToString(map.type()) + " " + std::to_string(map.cols) + "x" +
         std::to_string(map.rows);
}

void require_finite(float value, int x, int y, const std::string& name) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(name + " is not finite at (" + std::to_string(x) + ", " +
                                std::to_string(y) + ") where the ground truth is valid");
  }
}

struct Valid {
  float low;
  float high;
  bool operator()(float g) const { return valid_ground_truth(g, low, high); }
};

// Nearest source pixel of (x, y) under the flow; false when it falls outside the image.
bool warped_position(const cv::Mat& flow, int x, int y, int* xs, int* ys) {
  if (flow.empty()) {
    *xs = x;
    *ys = y;
    return true;
  }
  const cv::Vec2f uv = flow.at<cv::Vec2f>(y, x);
  const double sx = std::nearbyint(static_cast<double>(x) + uv[0]);
  const double sy = std::nearbyint(static_cast<double>(y) + uv[1]);
  if (!(sx >= 0 && sy >= 0 && sx < flow.cols && sy < flow.rows)) return false;  // NaN too
  *xs = static_cast<int>(sx);
  *ys = static_cast<int>(sy);
  return true;
}

double flow_magnitude(const cv::Mat& flow, int x, int y) {
  if (flow.empty()) return 0.0;
  const cv::Vec2f uv = flow.at<cv::Vec2f>(y, x);
  return std::hypot(static_cast<double>(uv[0]), static_cast<double>(uv[1]));
}

void require_pair_inputs(const cv::Mat& prediction_prev, const cv::Mat& ground_truth_prev,
                         const cv::Mat& prediction, const cv::Mat& ground_truth,
                         const cv::Mat& flow) {
  require_disparity_map(prediction_prev, "previous prediction");
  require_disparity_map(ground_truth_prev, "previous ground truth");
  require_disparity_map(prediction, "prediction");
  require_disparity_map(ground_truth, "ground truth");
  require_same_size(prediction_prev, ground_truth, "previous prediction", "ground truth");
  require_same_size(ground_truth_prev, ground_truth, "previous ground truth", "ground truth");
  require_same_size(prediction, ground_truth, "prediction", "ground truth");
  if (flow.empty()) return;
  if (flow.type() != CV_32FC2) {
    throw std::invalid_argument("flow must be CV_32FC2, got " + describe(flow));
  }
  require_same_size(flow, ground_truth, "flow", "ground truth");
}

}  // namespace

namespace {

// One entry per metric, in the order of metric_keys(): its key in JSON, CSV and reports, and its
// field. A new metric is a field of MetricValues, its computation here and one entry.
constexpr KeyedTable<MetricValues, 6> kMetrics(
    "metric", {{{"EPE_px", &MetricValues::epe_px},
                {"bad3_pct", &MetricValues::bad3_pct},
                {"TEPE_px", &MetricValues::tepe_px},
                {"TEPE_bad3_pct", &MetricValues::tepe_bad3_pct},
                {"TEPE_r", &MetricValues::tepe_r},
                {"TEPE_r_bad100_pct", &MetricValues::tepe_r_bad100_pct}}});

}  // namespace

const std::array<const char*, 6>& metric_keys() { return kMetrics.keys(); }
double& metric_value(MetricValues& values, std::size_t key) { return kMetrics.value(values, key); }
double metric_value(const MetricValues& values, std::size_t key) {
  return kMetrics.value(values, key);
}

void require_same_size(const cv::Mat& a, const cv::Mat& b, const std::string& name_a,
                       const std::string& name_b) {
  if (a.size() != b.size()) {
    throw std::invalid_argument(name_a + " is " + describe(a) + " but " + name_b + " is " +
                                describe(b) + "; they must have one size");
  }
}

void require_disparity_map(const cv::Mat& map, const std::string& name) {
  if (map.empty() || map.type() != CV_32FC1) {
    throw std::invalid_argument(name + " must be a non-empty CV_32FC1 map, got " + describe(map));
  }
}

FrameErrors codd_frame_errors(const cv::Mat& prediction, const cv::Mat& ground_truth,
                              const CoddOptions& options) {
  require_disparity_map(prediction, "prediction");
  require_disparity_map(ground_truth, "ground truth");
  require_same_size(prediction, ground_truth, "prediction", "ground truth");
  const Valid valid{options.min_disparity, options.max_disparity};
  double sum = 0.0;
  std::size_t count = 0, bad = 0;
  for (int y = 0; y < ground_truth.rows; ++y) {
    const float* g = ground_truth.ptr<float>(y);
    const float* d = prediction.ptr<float>(y);
    for (int x = 0; x < ground_truth.cols; ++x) {
      if (!valid(g[x])) continue;
      require_finite(d[x], x, y, "prediction");
      const double error = std::abs(static_cast<double>(d[x]) - g[x]);
      sum += error;
      bad += error > options.bad_threshold;
      ++count;
    }
  }
  FrameErrors errors;
  errors.pixels = count;
  if (count > 0) {
    errors.epe_px = sum / static_cast<double>(count);
    errors.bad3_pct = 100.0 * static_cast<double>(bad) / static_cast<double>(count);
  }
  return errors;
}

PairErrors codd_pair_errors(const cv::Mat& prediction_prev, const cv::Mat& ground_truth_prev,
                            const cv::Mat& prediction, const cv::Mat& ground_truth,
                            const cv::Mat& flow_prev_to_current, const CoddOptions& options) {
  require_pair_inputs(prediction_prev, ground_truth_prev, prediction, ground_truth,
                      flow_prev_to_current);
  const cv::Mat& flow = flow_prev_to_current;
  const Valid valid{options.min_disparity, options.max_disparity};
  double sum = 0.0, sum_ratio = 0.0;
  std::size_t count = 0, bad = 0, bad_ratio = 0;
  for (int y = 0; y < ground_truth.rows; ++y) {
    for (int x = 0; x < ground_truth.cols; ++x) {
      const float g_prev = ground_truth_prev.at<float>(y, x);
      int xs = 0, ys = 0;
      if (!valid(g_prev) || !warped_position(flow, x, y, &xs, &ys)) continue;
      const float g_warped = ground_truth.at<float>(ys, xs);
      if (!valid(g_warped) || !valid(ground_truth.at<float>(y, x))) continue;
      if (!(flow_magnitude(flow, x, y) < options.max_flow)) continue;
      const float d_prev = prediction_prev.at<float>(y, x);
      const float d_warped = prediction.at<float>(ys, xs);
      require_finite(d_prev, x, y, "previous prediction");
      require_finite(d_warped, xs, ys, "prediction");
      const double gt_change = static_cast<double>(g_warped) - g_prev;
      const double error = std::abs((static_cast<double>(d_warped) - d_prev) - gt_change);
      const double ratio = error / (std::abs(gt_change) + options.relative_epsilon);
      sum += error;
      sum_ratio += ratio;
      bad += error > options.bad_threshold;
      bad_ratio += ratio > 1.0;
      ++count;
    }
  }
  PairErrors errors;
  errors.pixels = count;
  if (count == 0) return errors;
  const double n = static_cast<double>(count);
  errors.tepe_px = sum / n;
  errors.tepe_bad3_pct = 100.0 * static_cast<double>(bad) / n;
  errors.tepe_r = sum_ratio / n;
  errors.tepe_r_bad100_pct = 100.0 * static_cast<double>(bad_ratio) / n;
  return errors;
}

cv::Mat warp_nearest(const cv::Mat& image, const cv::Mat& flow) {
  require_disparity_map(image, "image");
  if (flow.empty() || flow.type() != CV_32FC2) {
    throw std::invalid_argument("flow must be a non-empty CV_32FC2 map, got " + describe(flow));
  }
  require_same_size(flow, image, "flow", "image");
  cv::Mat warped(image.size(), CV_32FC1, cv::Scalar(0));
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      int xs = 0, ys = 0;
      if (warped_position(flow, x, y, &xs, &ys)) warped.at<float>(y, x) = image.at<float>(ys, xs);
    }
  }
  return warped;
}

}  // namespace tistsl::stages
