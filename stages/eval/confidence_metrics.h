// Whether a per-pixel confidence W in [0, 1] deserves trust: how well a low W marks the pixels
// whose disparity error exceeds a threshold, over the pixels with valid ground truth.
//
// AUROC = P(a random positive scores above a random negative), ties counting 1/2: the
// Mann-Whitney U with average ranks divided by (positives * negatives). For confidence the score
// is 1 - W and a positive is a pixel with |d - g| > threshold: 1 = every bad pixel has a lower W
// than every good one, 0.5 = chance (a constant W gives exactly 0.5), 0 = inverted. NaN when there
// is no positive or no negative. Units: disparity in pixels, percentages in 0..100. The free
// functions are stateless and thread-safe; LibTorch-free, so training and protocol code can feed
// in-memory frames (ST-CFM weights) as `tistsl eval --confidence` feeds files.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "stages/eval/disparity_metrics.h"

namespace tistsl::stages {

// AUROC of `scores` against the parallel labels `positives` (see above), O(n log n). Throws
// std::invalid_argument when the sizes differ or a score is NaN.
double auroc(const std::vector<double>& scores, const std::vector<bool>& positives);

// The same from histograms: `positives[b]` and `negatives[b]` count the samples whose score falls
// in bin b, bins in ascending score; samples in one bin tie. Throws std::invalid_argument when the
// sizes differ.
double auroc_of_histograms(const std::vector<std::uint64_t>& positives,
                           const std::vector<std::uint64_t>& negatives);

struct ConfidenceOptions {
  float min_disparity = 1.0f;    // ground truth valid when min < g < max (CODD's rule), px
  float max_disparity = 210.0f;  // px
  float error_threshold = 1.0f;  // a positive has |d - g| > this, px
};

// The numbers of a frame set; NaN where undefined (no valid pixel, or AUROC without both classes).
struct ConfidenceValues {
  double auroc = kUndefined;      // AUROC of 1 - W against |d - g| > threshold
  double mean = kUndefined;       // mean W
  double low_pct = kUndefined;    // % of pixels with W < 0.5
  double error_pct = kUndefined;  // % of pixels with |d - g| > threshold (the positives' base rate)
  std::size_t pixels = 0;         // valid ground-truth pixels
};

// The JSON/CSV keys, in the order of ConfidenceValues: confidence_auroc, confidence_mean,
// confidence_low_pct, error_gt1px_pct (the key assumes the default 1 px threshold).
const std::array<const char*, 4>& confidence_keys();

// The value of key number `key` (0..3, as confidence_keys()); throws std::out_of_range otherwise.
double confidence_value(const ConfidenceValues& values, std::size_t key);
double& confidence_value(ConfidenceValues& values, std::size_t key);

// Streams frames of any number and size into the values above without keeping pixels. For the
// AUROC W is quantised to 65536 levels, round(W * 65535): exact for W read from 8-bit (v / 255
// lands on level 257 v) and 16-bit PNGs (v / 65535 on level v); float W closer than 1 / 65535
// may tie. Memory is two 65536-bin histograms (1 MiB); sums are kept in double. Not thread-safe:
// one accumulator per sequence (or per set of frames to pool).
class ConfidenceAccumulator {
 public:
  static constexpr int kLevels = 65536;  // W quantisation levels for the AUROC

  explicit ConfidenceAccumulator(ConfidenceOptions options = {});

  // Adds one frame: CV_32FC1 prediction and ground-truth disparity (px) and confidence W, all of
  // one size (frames may differ in size). Throws std::invalid_argument for other types or sizes,
  // or when at a valid pixel the prediction is not finite or W is not finite within [0, 1] (its
  // position named); a rejected frame adds nothing.
  void add(const cv::Mat& prediction, const cv::Mat& ground_truth, const cv::Mat& confidence);

  ConfidenceValues values() const;

 private:
  void require_valid_values(const cv::Mat& prediction, const cv::Mat& ground_truth,
                            const cv::Mat& confidence) const;
  template <typename Visit>
  void for_each_valid_pixel(const cv::Mat& prediction, const cv::Mat& ground_truth,
                            const cv::Mat& confidence, Visit&& visit) const;

  ConfidenceOptions options_;
  std::vector<std::uint64_t> positives_;  // per score level 65535 - round(W * 65535)
  std::vector<std::uint64_t> negatives_;
  double sum_ = 0.0;        // of W
  std::size_t low_ = 0;     // pixels with W < 0.5
  std::size_t pixels_ = 0;  // valid pixels
};

}  // namespace tistsl::stages
