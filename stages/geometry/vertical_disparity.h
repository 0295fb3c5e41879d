// A check that a supposedly rectified stereo pair really has its rows aligned: ORB features are
// matched left to right (Lowe's ratio test, then RANSAC on the fundamental matrix to drop wrong
// matches without assuming rectification) and the vertical offsets of the surviving matches are
// summarised. Used by `tistsl infer` and `tistsl rectify` to warn about unrectified input.
// Stateless and thread-safe.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace tistsl::stages {

struct VerticalDisparityOptions {
  int max_features = 3000;       // ORB features detected per image
  double ratio = 0.75;           // Lowe's ratio: best / second-best Hamming distance below this
  double ransac_px = 1.5;        // RANSAC threshold of the fundamental-matrix fit, pixels
  std::size_t min_matches = 20;  // fewer matches than this: the check is inconclusive
};

struct VerticalDisparity {
  std::size_t matches = 0;     // matches used (after the ratio test and RANSAC)
  double mean_abs_dy = 0.0;    // mean |y_right - y_left| over them, pixels
  double median_abs_dy = 0.0;  // median of the same, pixels
  double median_dx = 0.0;      // median x_left - x_right (a typical disparity), pixels
};

// Matched feature positions, left[i] <-> right[i], pixels.
struct FeatureMatches {
  std::vector<cv::Point2f> left, right;
};

// ORB matches that pass the ratio test and (with 8 or more) the RANSAC fundamental-matrix fit.
// Images as for measure_vertical_disparity.
FeatureMatches match_features(const cv::Mat& left, const cv::Mat& right,
                              const VerticalDisparityOptions& options = {});

// Measures a pair of 8-bit images (BGR or grey, sizes may differ). Throws std::invalid_argument
// for empty images or another depth. Fewer than 8 ratio-test matches leave RANSAC out.
VerticalDisparity measure_vertical_disparity(const cv::Mat& left, const cv::Mat& right,
                                             const VerticalDisparityOptions& options = {});

// One line for the user, or an empty string when the pair looks rectified: a warning when the
// median |dy| exceeds `threshold_px`, a note when fewer than `min_matches` matches were found.
// `what` names the pair (a path or "frame 0 of 'dir'").
std::string vertical_disparity_warning(
    const VerticalDisparity& measured, const std::string& what, double threshold_px = 1.0,
    std::size_t min_matches = VerticalDisparityOptions{}.min_matches);

// "N matches, median |dy| X px, mean |dy| Y px" for logs.
std::string describe(const VerticalDisparity& measured);

}  // namespace tistsl::stages
