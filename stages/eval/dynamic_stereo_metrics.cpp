#include "stages/eval/dynamic_stereo_metrics.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

namespace {

using Sums = DynamicStereoAccumulator::Sums;

// Their reduction: sum / clamp(count_nonzero, 1e-5), which is 0 when every error is 0.
double mean_over_nonzero(double sum, std::size_t nonzero) {
  return nonzero == 0 ? 0.0 : sum / static_cast<double>(nonzero);
}

double percent_over_nonzero(std::size_t bad, std::size_t nonzero) {
  return nonzero == 0 ? 0.0 : 100.0 * static_cast<double>(bad) / static_cast<double>(nonzero);
}

void add_error(Sums& sums, double error, double threshold) {
  sums.sum += error;
  sums.nonzero += error != 0.0;
  sums.bad += error > threshold;
}

}  // namespace

void DynamicStereoAccumulator::Sums::add(const Sums& other) {
  sum += other.sum;
  nonzero += other.nonzero;
  bad += other.bad;
}

DynamicStereoAccumulator::DynamicStereoAccumulator(DynamicStereoOptions options)
    : options_(options) {}

void DynamicStereoAccumulator::add(const cv::Mat& prediction, const cv::Mat& ground_truth) {
  require_disparity_map(prediction, "prediction");
  require_disparity_map(ground_truth, "ground truth");
  if (prediction.size() != ground_truth.size() ||
      (!previous_truth_.empty() && previous_truth_.size() != ground_truth.size())) {
    throw std::invalid_argument(
        "prediction and ground truth of every frame of a sequence must "
        "have one size");
  }
  cv::Mat x, y;
  const Sums frame = masked_frame(prediction, ground_truth, &x, &y);
  epe_.add(frame);
  frames_.push_back({mean_over_nonzero(frame.sum, frame.nonzero),
                     percent_over_nonzero(frame.bad, frame.nonzero), frame.nonzero});
  if (!previous_truth_.empty()) {
    Sums pair, pair_r;
    pair_sums(x, y, &pair, &pair_r);
    tepe_.add(pair);
    tepe_r_.add(pair_r);
    pairs_.push_back({mean_over_nonzero(pair.sum, pair.nonzero),
                      percent_over_nonzero(pair.bad, pair.nonzero),
                      mean_over_nonzero(pair_r.sum, pair_r.nonzero),
                      percent_over_nonzero(pair_r.bad, pair_r.nonzero), pair.nonzero});
  }
  previous_prediction_ = x;
  previous_truth_ = y;
}

DynamicStereoAccumulator::Sums DynamicStereoAccumulator::masked_frame(const cv::Mat& prediction,
                                                                      const cv::Mat& ground_truth,
                                                                      cv::Mat* x,
                                                                      cv::Mat* y) const {
  // x and y as their code masks them; y is NaN outside the mask so the pair step can find it.
  *x = cv::Mat(ground_truth.size(), CV_32FC1, cv::Scalar(0));
  *y = cv::Mat(ground_truth.size(), CV_32FC1, cv::Scalar(std::nanf("")));
  Sums frame;
  for (int r = 0; r < ground_truth.rows; ++r) {
    for (int c = 0; c < ground_truth.cols; ++c) {
      const float g = std::abs(ground_truth.at<float>(r, c));
      if (!(std::isfinite(g) && g != 0.0f && g < options_.max_disparity)) continue;
      const float d = prediction.at<float>(r, c);
      if (!std::isfinite(d)) {
        throw std::invalid_argument("prediction is not finite at (" + std::to_string(c) + ", " +
                                    std::to_string(r) + ") where the ground truth is valid");
      }
      x->at<float>(r, c) = d;
      y->at<float>(r, c) = g;
      add_error(frame, std::abs(static_cast<double>(d) - g), options_.bad_threshold);
    }
  }
  return frame;
}

void DynamicStereoAccumulator::pair_sums(const cv::Mat& x, const cv::Mat& y, Sums* pair,
                                         Sums* pair_r) const {
  for (int r = 0; r < y.rows; ++r) {
    for (int c = 0; c < y.cols; ++c) {
      const float y0 = previous_truth_.at<float>(r, c), y1 = y.at<float>(r, c);
      if (std::isnan(y0) || std::isnan(y1)) continue;  // outside the pair's mask
      const double gt_change = static_cast<double>(y0) - y1;
      const double prediction_change =
          static_cast<double>(previous_prediction_.at<float>(r, c)) - x.at<float>(r, c);
      const double error = std::abs(prediction_change - gt_change);
      add_error(*pair, error, options_.bad_threshold);
      add_error(*pair_r, error / (std::abs(gt_change) + options_.relative_epsilon), 1.0);
    }
  }
}

MetricValues DynamicStereoAccumulator::values() const {
  MetricValues values;
  if (frames_.empty()) return values;
  values.epe_px = mean_over_nonzero(epe_.sum, epe_.nonzero);
  values.bad3_pct = percent_over_nonzero(epe_.bad, epe_.nonzero);
  if (pairs_.empty()) return values;
  values.tepe_px = mean_over_nonzero(tepe_.sum, tepe_.nonzero);
  values.tepe_bad3_pct = percent_over_nonzero(tepe_.bad, tepe_.nonzero);
  values.tepe_r = mean_over_nonzero(tepe_r_.sum, tepe_r_.nonzero);
  values.tepe_r_bad100_pct = percent_over_nonzero(tepe_r_.bad, tepe_r_.nonzero);
  return values;
}

MetricValues length_weighted_mean(const std::vector<MetricValues>& values,
                                  const std::vector<std::size_t>& frames) {
  if (values.size() != frames.size()) {
    throw std::invalid_argument("length_weighted_mean: " + std::to_string(values.size()) +
                                " value sets but " + std::to_string(frames.size()) +
                                " frame counts");
  }
  MetricValues mean;
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    double weighted = 0.0, total = 0.0;
    for (std::size_t s = 0; s < values.size(); ++s) {
      const double value = metric_value(values[s], key);
      if (std::isnan(value)) continue;
      weighted += value * static_cast<double>(frames[s]);
      total += static_cast<double>(frames[s]);
    }
    if (total > 0) metric_value(mean, key) = weighted / total;
  }
  return mean;
}

}  // namespace tistsl::stages
