// The classical baseline: OpenCV's semi-global block matching (StereoSGBM) as a matcher stage,
// with sub-pixel disparities and a left-right consistency check.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "stages/stage.h"

namespace tistsl::stages {

struct SgbmOptions {
  int min_disparity = 0;              // px, smallest disparity searched
  int num_disparities = 128;          // px, search range; positive and divisible by 16
  int block_size = 5;                 // px, odd matching block side (P1 = 8*3*b^2, P2 = 32*3*b^2)
  int uniqueness = 10;                // percent margin of the best cost over the second best
  int speckle_window = 100;           // px, largest speckle removed; 0 = no speckle filter
  int speckle_range = 2;              // px, disparity variation inside a speckle
  bool left_right_check = true;       // drop pixels whose right-view match disagrees
  double left_right_tolerance = 1.0;  // px, largest accepted left-right disagreement
  std::string mode = "sgbm";          // sgbm (5 directions) | hh (8 directions) | 3way (fastest)
};

// Throws std::invalid_argument naming the option and the rule (e.g. "SGBM num_disparities must
// be positive and divisible by 16, got 100").
void validate(const SgbmOptions& options);

// Keys "sgbm.min_disparity", "sgbm.num_disparities", "sgbm.block_size", "sgbm.uniqueness",
// "sgbm.speckle_window", "sgbm.speckle_range", "sgbm.lr_check", "sgbm.lr_tolerance",
// "sgbm.mode"; absent keys keep the defaults above. Validates the result.
SgbmOptions sgbm_options_from(const StageOptions& options);

// Rectified CV_8UC3 (or CV_8UC1) pair of equal size -> CV_32FC1 left disparity in px with 1/16
// px resolution; pixels without a match, failing the uniqueness or left-right check, or with a
// disparity <= 0 are 0 (unknown). Stateless and thread-safe. Throws std::invalid_argument for
// empty images, other types or sizes that differ.
cv::Mat sgbm_disparity(const cv::Mat& left, const cv::Mat& right, const SgbmOptions& options);

// The stage: kParallel (every call builds its own cv::StereoSGBM, whose compute() keeps buffers).
std::unique_ptr<MatcherStage> create_sgbm_matcher(const SgbmOptions& options);

}  // namespace tistsl::stages
