// The DynamicStereo variant of the six metrics (`--protocol dynamicstereo`), as computed by
// facebookresearch/dynamic_stereo (evaluation/utils/eval_utils.py, eval_endpoint_error_sequence,
// and utils.py, aggregate_eval_results):
//
// - ground truth y = |g|, valid where g is finite, g != 0 and |g| < max_disparity (512); the
//   prediction x and y are zeroed outside the valid mask;
// - EPE: e = |x - y| per pixel; the sequence value is sum(e) / count(e != 0) over all pixels of all
//   frames (pixels with exactly zero error leave the denominator, as in their code), bad3 =
//   count(e > 3) / count(e != 0);
// - TEPE, pixel-aligned (no flow): for each pair (t, t+1), on the pixels valid in both,
//   e = |(x_t - x_{t+1}) - (y_t - y_{t+1})|, pooled over all pairs of the sequence the same way;
// - TEPE_r (from that file's earlier revision, commit 0672a03, `temp_epe_r`):
//   r = e / (|y_t - y_{t+1}| + 1e-3), pooled the same way; TEPE_r_bad100 = count(r > 1) / count(r
//   != 0);
// - a sequence whose errors are all zero scores 0 (their clamp of the count at 1e-5);
// - the summary is the mean over sequences weighted by their frame counts (length-weighted).
// Percentages are 0..100, errors pixels. Per-frame values (one frame's or one pair's sums over its
// own non-zero count) are kept for curves. Not thread-safe: one accumulator per sequence.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

#include "stages/eval/disparity_metrics.h"

namespace tistsl::stages {

struct DynamicStereoOptions {
  float max_disparity = 512.0f;    // ground truth valid when 0 < |g| < this, px
  float bad_threshold = 3.0f;      // px
  double relative_epsilon = 1e-3;  // TEPE_r denominator |y_t - y_{t+1}| + this, px
};

// Running sums of one sequence; frames are added in order.
class DynamicStereoAccumulator {
 public:
  explicit DynamicStereoAccumulator(DynamicStereoOptions options = {});

  // Adds the next frame (CV_32FC1 prediction and ground truth of the sequence's one size).
  // Throws std::invalid_argument for other types or sizes, or a prediction that is not finite
  // at a valid pixel.
  void add(const cv::Mat& prediction, const cv::Mat& ground_truth);

  std::size_t frames() const { return frames_.size(); }
  MetricValues values() const;  // the sequence's six values
  const std::vector<FrameErrors>& frame_errors() const { return frames_; }
  const std::vector<PairErrors>& pair_errors() const { return pairs_; }  // pair i = (i, i+1)

  // Sum, non-zero count and count above the bad threshold of one kind of error.
  struct Sums {
    double sum = 0.0;
    std::size_t nonzero = 0;
    std::size_t bad = 0;
    void add(const Sums& other);
  };

 private:
  // Masks one frame into x and y (NaN where invalid) and returns its EPE sums.
  Sums masked_frame(const cv::Mat& prediction, const cv::Mat& ground_truth, cv::Mat* x,
                    cv::Mat* y) const;
  // TEPE and TEPE_r sums of the pair (previous frame, x/y).
  void pair_sums(const cv::Mat& x, const cv::Mat& y, Sums* pair, Sums* pair_r) const;

  DynamicStereoOptions options_;
  cv::Mat previous_prediction_;  // masked x_{t-1}
  cv::Mat previous_truth_;       // masked y_{t-1}, NaN where invalid
  Sums epe_, tepe_, tepe_r_;
  std::vector<FrameErrors> frames_;
  std::vector<PairErrors> pairs_;
};

// Length-weighted mean: sum(value_s * frames_s) / sum(frames_s) per key over the sequences that
// define it. `values` and `frames` are parallel. Throws std::invalid_argument when their sizes
// differ.
MetricValues length_weighted_mean(const std::vector<MetricValues>& values,
                                  const std::vector<std::size_t>& frames);

}  // namespace tistsl::stages
