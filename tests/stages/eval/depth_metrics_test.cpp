// SCARED depth MAE: depth = f * B / d against ground-truth depth, with the coverage rule.
#include "stages/eval/depth_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tistsl::stages {
namespace {

TEST(DepthErrors, MeanAbsoluteDepthErrorInMillimetres) {
  const DepthOptions options{100.0, 5.0};                        // f * B = 500 px mm
  cv::Mat disparity = (cv::Mat_<float>(2, 2) << 10, 20, 0, 25);  // depth 50, 25, -, 20 mm
  cv::Mat depth = (cv::Mat_<float>(2, 2) << 40, 25, 30, NAN);
  const DepthErrors errors = depth_errors(disparity, depth, options);
  EXPECT_DOUBLE_EQ(errors.coverage, 0.75);  // 3 of 4 pixels have ground truth
  EXPECT_EQ(errors.pixels, 2u);             // the zero disparity has no depth: left out
  EXPECT_DOUBLE_EQ(errors.mae, (10.0 + 0.0) / 2.0);
}

TEST(DepthErrors, SkipsFramesBelowTenPercentCoverage) {
  const DepthOptions options{100.0, 5.0};
  cv::Mat disparity(10, 10, CV_32FC1, cv::Scalar(10));
  cv::Mat depth(10, 10, CV_32FC1, cv::Scalar(0));
  depth(cv::Rect(0, 0, 9, 1)).setTo(50);  // 9% known
  EXPECT_TRUE(std::isnan(depth_errors(disparity, depth, options).mae));
  depth.at<float>(1, 0) = 50;  // 10% known
  EXPECT_DOUBLE_EQ(depth_errors(disparity, depth, options).mae, 0.0);
}

TEST(DepthErrors, RejectsBadInputs) {
  const cv::Mat disparity(2, 2, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(depth_errors(disparity, cv::Mat(2, 3, CV_32FC1), {100, 5}), std::invalid_argument);
  EXPECT_THROW(depth_errors(disparity, disparity, {0, 5}), std::invalid_argument);
  EXPECT_THROW(depth_errors(disparity, disparity, {100, -1}), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
