#include "stages/matchers/sgbm_matcher.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "stages/synth/synthetic_video.h"

namespace tistsl::stages {
namespace {

// A random texture, blurred a little so that sub-pixel matching has gradients to work with.
cv::Mat texture(int rows, int cols) {
  cv::Mat noise(rows, cols, CV_8UC3);
  cv::randu(noise, 0, 256);
  cv::GaussianBlur(noise, noise, cv::Size(3, 3), 0.8);
  return noise;
}

// The right view of a scene whose left pixel x matches right pixel x - d(x, y).
cv::Mat right_view(const cv::Mat& left, const cv::Mat& disparity) {
  cv::Mat map_x(left.size(), CV_32FC1), map_y(left.size(), CV_32FC1);
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x < left.cols; ++x) {
      map_x.at<float>(y, x) = static_cast<float>(x) + disparity.at<float>(y, x);
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  }
  cv::Mat right;
  cv::remap(left, right, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return right;
}

struct Score {
  double epe = 0;      // px, over pixels with ground truth and an estimate
  double density = 0;  // share of ground-truth pixels with an estimate
};

Score score(const cv::Mat& estimate, const cv::Mat& truth, const cv::Rect& region) {
  double sum = 0;
  int known = 0, matched = 0;
  for (int y = region.y; y < region.y + region.height; ++y) {
    for (int x = region.x; x < region.x + region.width; ++x) {
      const float gt = truth.at<float>(y, x), d = estimate.at<float>(y, x);
      if (gt <= 0) continue;
      ++known;
      if (d <= 0) continue;
      ++matched;
      sum += std::abs(d - gt);
    }
  }
  return {matched ? sum / matched : 1e9, known ? static_cast<double>(matched) / known : 0.0};
}

SgbmOptions small_range() {
  SgbmOptions options;
  options.num_disparities = 32;
  return options;
}

TEST(SgbmMatcher, RecoversASubPixelShift) {
  const cv::Mat left = texture(96, 160);
  const cv::Mat truth(left.size(), CV_32FC1, cv::Scalar(7.5f));
  const cv::Mat disparity = sgbm_disparity(left, right_view(left, truth), small_range());
  ASSERT_EQ(disparity.type(), CV_32FC1);
  ASSERT_EQ(disparity.size(), left.size());
  const Score s = score(disparity, truth, cv::Rect(8, 8, 144, 80));
  EXPECT_LT(s.epe, 0.3) << "density " << s.density;
  EXPECT_GT(s.density, 0.9);
}

TEST(SgbmMatcher, MatchesTheLeftBorderThanksToPadding) {
  const cv::Mat left = texture(96, 160);
  const cv::Mat truth(left.size(), CV_32FC1, cv::Scalar(6.0f));
  const cv::Mat disparity = sgbm_disparity(left, right_view(left, truth), small_range());
  // Columns 8..31 lie inside OpenCV's unmatched margin of 32 columns without the padding.
  const Score s = score(disparity, truth, cv::Rect(8, 8, 24, 80));
  EXPECT_GT(s.density, 0.8);
  EXPECT_LT(s.epe, 0.5);
}

TEST(SgbmMatcher, LeftRightCheckRemovesOccludedPixels) {
  const cv::Mat left = texture(96, 160);
  // Background at 4 px; a near square at 16 px, seen at x 80..119 in the left view and so at
  // 64..103 in the right one, where it hides the background that left pixels 68..79 see.
  cv::Mat right_disparity(left.size(), CV_32FC1, cv::Scalar(4.0f));
  right_disparity(cv::Rect(64, 24, 40, 48)).setTo(16.0f);
  const cv::Mat right = right_view(left, right_disparity);
  const cv::Rect occluded(69, 30, 10, 36);
  SgbmOptions checked = small_range(), unchecked = small_range();
  unchecked.left_right_check = false;
  const cv::Mat with_check = sgbm_disparity(left, right, checked);
  const cv::Mat without_check = sgbm_disparity(left, right, unchecked);
  const auto valid_share = [&](const cv::Mat& d) {
    return cv::countNonZero(d(occluded) > 0) / static_cast<double>(occluded.area());
  };
  EXPECT_LT(valid_share(with_check), 0.5 * valid_share(without_check))
      << valid_share(with_check) << " vs " << valid_share(without_check);
}

TEST(SgbmMatcher, SyntheticVideoEndPointError) {
  SynthOptions options;
  options.width = 192;
  options.height = 144;
  options.frames = 2;
  SequencePtr video = open_synthetic_sequence(options);
  auto matcher = create_sgbm_matcher(small_range());
  EXPECT_EQ(matcher->concurrency(), Concurrency::kParallel);
  for (std::size_t i = 0; i < video->size(); ++i) {
    const StereoFrame frame = video->read(i);
    const Score s = score(matcher->process(frame), frame.disparity,
                          cv::Rect(0, 0, frame.left.cols, frame.left.rows));
    std::cout << "synthetic frame " << i << ": SGBM EPE " << s.epe << " px, density " << s.density
              << "\n";
    EXPECT_LT(s.epe, 1.0);
    EXPECT_GT(s.density, 0.6);
  }
}

TEST(SgbmMatcher, ReadsItsOptionsByKey) {
  const SgbmOptions o = sgbm_options_from(
      {{"sgbm.num_disparities", "64"}, {"sgbm.block_size", "7"}, {"sgbm.lr_check", "false"}});
  EXPECT_EQ(o.num_disparities, 64);
  EXPECT_EQ(o.block_size, 7);
  EXPECT_FALSE(o.left_right_check);
  EXPECT_NE(create_sgbm_matcher(o)->summary().find("block 7"), std::string::npos);
}

TEST(SgbmMatcher, RejectsBadOptions) {
  SgbmOptions o;
  o.num_disparities = 100;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.block_size = 4;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.mode = "fast";
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.left_right_tolerance = -1;
  EXPECT_THROW(validate(o), std::invalid_argument);
  EXPECT_THROW(sgbm_options_from({{"sgbm.block_size", "seven"}}), std::invalid_argument);
  try {
    sgbm_options_from({{"sgbm.num_disparities", "100"}});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SGBM num_disparities must be positive and divisible by 16, got 100");
  }
}

TEST(SgbmMatcher, RejectsPairsOfDifferentSizeOrType) {
  const cv::Mat left = texture(32, 48);
  EXPECT_THROW(sgbm_disparity(left, texture(32, 40), small_range()), std::invalid_argument);
  cv::Mat float_left;
  left.convertTo(float_left, CV_32FC3);
  EXPECT_THROW(sgbm_disparity(float_left, float_left, small_range()), std::invalid_argument);
  EXPECT_THROW(sgbm_disparity(cv::Mat(), cv::Mat(), small_range()), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
