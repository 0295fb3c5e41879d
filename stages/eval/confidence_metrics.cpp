#include "stages/eval/confidence_metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "stages/eval/keyed_fields.h"

namespace tistsl::stages {

namespace {

void require_frame(const cv::Mat& map, const cv::Mat& ground_truth, const std::string& name) {
  require_disparity_map(map, name);
  require_same_size(map, ground_truth, name, "ground truth");
}

std::string position(int x, int y) {
  return "(" + std::to_string(x) + ", " + std::to_string(y) + ")";
}

}  // namespace

double auroc_of_histograms(const std::vector<std::uint64_t>& positives,
                           const std::vector<std::uint64_t>& negatives) {
  if (positives.size() != negatives.size()) {
    throw std::invalid_argument("auroc histograms must have one size, got " +
                                std::to_string(positives.size()) + " and " +
                                std::to_string(negatives.size()) + " bins");
  }
  // Ascending score: a positive in bin b beats every negative below b and ties with those in b,
  // which is the Mann-Whitney U with average ranks.
  double u = 0.0, negatives_below = 0.0, positive_count = 0.0;
  for (std::size_t b = 0; b < positives.size(); ++b) {
    const double p = static_cast<double>(positives[b]), n = static_cast<double>(negatives[b]);
    u += p * (negatives_below + 0.5 * n);
    negatives_below += n;
    positive_count += p;
  }
  if (positive_count == 0.0 || negatives_below == 0.0) return kUndefined;
  return u / (positive_count * negatives_below);
}

double auroc(const std::vector<double>& scores, const std::vector<bool>& positives) {
  if (scores.size() != positives.size()) {
    throw std::invalid_argument("auroc needs one label per score, got " +
                                std::to_string(scores.size()) + " scores and " +
                                std::to_string(positives.size()) + " labels");
  }
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (std::isnan(scores[i])) {
      throw std::invalid_argument("auroc scores must not be NaN, score " + std::to_string(i) +
                                  " is");
    }
  }
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return scores[a] < scores[b]; });
  // One bin per distinct score, so equal scores tie exactly.
  std::vector<std::uint64_t> bin_positives, bin_negatives;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (i == 0 || scores[order[i]] != scores[order[i - 1]]) {
      bin_positives.push_back(0);
      bin_negatives.push_back(0);
    }
    ++(positives[order[i]] ? bin_positives : bin_negatives).back();
  }
  return auroc_of_histograms(bin_positives, bin_negatives);
}

namespace {

// One entry per statistic, in the order of confidence_keys(), as kMetrics in disparity_metrics.cpp.
constexpr KeyedTable<ConfidenceValues, 4> kConfidenceStatistics(
    "confidence", {{{"confidence_auroc", &ConfidenceValues::auroc},
                    {"confidence_mean", &ConfidenceValues::mean},
                    {"confidence_low_pct", &ConfidenceValues::low_pct},
                    {"error_gt1px_pct", &ConfidenceValues::error_pct}}});

}  // namespace

const std::array<const char*, 4>& confidence_keys() { return kConfidenceStatistics.keys(); }
double& confidence_value(ConfidenceValues& values, std::size_t key) {
  return kConfidenceStatistics.value(values, key);
}
double confidence_value(const ConfidenceValues& values, std::size_t key) {
  return kConfidenceStatistics.value(values, key);
}

ConfidenceAccumulator::ConfidenceAccumulator(ConfidenceOptions options)
    : options_(options), positives_(kLevels, 0), negatives_(kLevels, 0) {}

// Calls visit(prediction, ground truth, confidence, x, y) for every pixel whose ground truth is
// valid, in row order.
template <typename Visit>
void ConfidenceAccumulator::for_each_valid_pixel(const cv::Mat& prediction,
                                                 const cv::Mat& ground_truth,
                                                 const cv::Mat& confidence, Visit&& visit) const {
  for (int y = 0; y < ground_truth.rows; ++y) {
    const float* g = ground_truth.ptr<float>(y);
    const float* d = prediction.ptr<float>(y);
    const float* w = confidence.ptr<float>(y);
    for (int x = 0; x < ground_truth.cols; ++x) {
      if (valid_ground_truth(g[x], options_.min_disparity, options_.max_disparity)) {
        visit(d[x], g[x], w[x], x, y);
      }
    }
  }
}

void ConfidenceAccumulator::add(const cv::Mat& prediction, const cv::Mat& ground_truth,
                                const cv::Mat& confidence) {
  require_disparity_map(ground_truth, "ground truth");
  require_frame(prediction, ground_truth, "prediction");
  require_frame(confidence, ground_truth, "confidence");
  require_valid_values(prediction, ground_truth, confidence);
  const double top = kLevels - 1;
  for_each_valid_pixel(
      prediction, ground_truth, confidence, [&](float d, float g, float w, int, int) {
        const bool positive = std::abs(static_cast<double>(d) - g) > options_.error_threshold;
        // Score 1 - W in ascending bins: level 65535 - round(W * 65535), computed from W so 8- and
        // 16-bit values land on their exact level.
        const auto level = static_cast<std::size_t>(top - std::nearbyint(w * top));
        ++(positive ? positives_ : negatives_)[level];
        sum_ += w;
        low_ += w < 0.5f;
        ++pixels_;
      });
}

// A separate pass before any count changes, so a rejected frame leaves the accumulator as it was.
void ConfidenceAccumulator::require_valid_values(const cv::Mat& prediction,
                                                 const cv::Mat& ground_truth,
                                                 const cv::Mat& confidence) const {
  for_each_valid_pixel(
      prediction, ground_truth, confidence, [](float d, float, float w, int x, int y) {
        if (!std::isfinite(d)) {
          throw std::invalid_argument("prediction is not finite at " + position(x, y) +
                                      " where the ground truth is valid");
        }
        if (!(w >= 0.0f && w <= 1.0f)) {  // NaN fails too
          throw std::invalid_argument("confidence must be finite and within [0, 1], got " +
                                      std::to_string(w) + " at " + position(x, y));
        }
      });
}

ConfidenceValues ConfidenceAccumulator::values() const {
  ConfidenceValues values;
  values.pixels = pixels_;
  if (pixels_ == 0) return values;
  const double n = static_cast<double>(pixels_);
  std::uint64_t positive = 0;
  for (const std::uint64_t count : positives_) positive += count;
  values.auroc = auroc_of_histograms(positives_, negatives_);
  values.mean = sum_ / n;
  values.low_pct = 100.0 * static_cast<double>(low_) / n;
  values.error_pct = 100.0 * static_cast<double>(positive) / n;
  return values;
}

}  // namespace tistsl::stages
