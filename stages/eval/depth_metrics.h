// SCARED depth error: mean absolute depth error in millimetres between a predicted disparity map,
// turned into depth with depth = f * B / d (stages/geometry/depth.h), and a ground-truth depth
// map, on frames whose ground truth covers at least 10% of the image (the SCARED protocol).
// Stateless and thread-safe.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>

#include "stages/eval/disparity_metrics.h"

namespace tistsl::stages {

struct DepthOptions {
  double focal_px = 0.0;       // rectified focal length, px
  double baseline = 0.0;       // baseline, mm (depth comes out in these units)
  double min_coverage = 0.10;  // frames with a smaller fraction of known ground truth are skipped
};

struct DepthErrors {
  double mae = kUndefined;  // mean |f*B/d - Z| over the pixels below, in the baseline's units
  double coverage = 0.0;    // fraction of pixels with known ground truth, 0..1
  std::size_t pixels = 0;   // pixels averaged (0 when the frame is skipped)
};

// Pixels averaged: ground-truth depth finite and > 0 and predicted disparity finite and > 0
// (a non-positive disparity has no depth; such pixels are left out, not clamped). mae is NaN when
// coverage < min_coverage or no pixel qualifies. Throws std::invalid_argument unless both maps
// are CV_32FC1 of one size and focal length and baseline are finite and positive.
DepthErrors depth_errors(const cv::Mat& prediction_disparity, const cv::Mat& ground_truth_depth,
                         const DepthOptions& options);

}  // namespace tistsl::stages
