#include "stages/synth/synthetic_video.h"

#include <gtest/gtest.h>

#include <functional>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/stages/synth/image_warp.h"

namespace tistsl::stages {
namespace {

using testing::mean_abs_difference;
using testing::sample_shifted;

SynthOptions small_options() {
  SynthOptions options;
  options.width = 160;
  options.height = 128;
  options.frames = 3;
  options.seed = 7;
  return options;
}



struct WarpCheck {
  double error;     // mean |reference - warped|, grey levels
  double unwarped;  // mean |reference - other|, the same pixels
};

// The left image against the right one warped by the disparity, on pixels with a match and no
// highlight in either view.
WarpCheck disparity_warp(const SynthFrame& frame) {
  const cv::Mat mask = (frame.disparity > 0) & (frame.highlight == 0);
  EXPECT_GT(cv::countNonZero(mask), static_cast<int>(frame.left.total() * 3 / 4));
  const cv::Mat warped = sample_shifted(frame.right, -frame.disparity, cv::Mat());
  return {mean_abs_difference(frame.left, warped, mask),
          mean_abs_difference(frame.left, frame.right, mask)};
}

// Frame t's left image against frame t + 1's warped back by the flow, on pixels that stay in
// the image and are not highlighted in either frame.
WarpCheck flow_warp(const SynthFrame& now, const SynthFrame& next) {
  std::vector<cv::Mat> flow(2);
  cv::split(now.flow, flow);
  const cv::Mat warped = sample_shifted(next.left, flow[0], flow[1]);
  const cv::Mat later_highlight = sample_shifted(next.highlight, flow[0], flow[1]);
  const cv::Mat all(now.left.size(), CV_8UC1, cv::Scalar(255));
  const cv::Mat inside = sample_shifted(all, flow[0], flow[1]) == 255;
  const cv::Mat mask = inside & (now.highlight == 0) & (later_highlight == 0);
  EXPECT_GT(cv::countNonZero(mask), static_cast<int>(now.left.total() * 2 / 3));
  return {mean_abs_difference(now.left, warped, mask),
          mean_abs_difference(now.left, next.left, mask)};
}

TEST(SyntheticVideo, RightWarpedByDisparityReproducesLeft) {
  const WarpCheck check = disparity_warp(SyntheticVideo(small_options()).render(0));
  std::cout << "disparity warp: mean abs error " << check.error
            << " grey levels; with zero disparity " << check.unwarped << "\n";
  EXPECT_LT(check.error, 0.5);
  EXPECT_GT(check.unwarped, 20.0 * check.error);
}

// The light travels with the camera, so shading changes a little between frames: this bounds the
// error at the default size and motion.
TEST(SyntheticVideo, NextLeftWarpedByFlowReproducesCurrentLeft) {
  SynthOptions options;
  options.frames = 2;
  const SyntheticVideo video(options);
  const WarpCheck check = flow_warp(video.render(0), video.render(1));
  std::cout << "flow warp: mean abs error " << check.error << " grey levels; with zero flow "
            << check.unwarped << "\n";
  EXPECT_LT(check.error, 1.0);
  EXPECT_GT(check.unwarped, 8.0 * check.error);
}

// Without translation the light stays put: what remains is 8-bit rounding and interpolation.
TEST(SyntheticVideo, FlowOfDeformationAndRotationIsExact) {
  SynthOptions options = small_options();
  options.camera_speed_mm = 0.0;
  options.camera_rotation_deg = 0.8;
  options.deformation_mm = 1.5;
  const SyntheticVideo video(options);
  const WarpCheck check = flow_warp(video.render(1), video.render(2));
  std::cout << "flow warp, still light: mean abs error " << check.error
            << " grey levels; with zero flow " << check.unwarped << "\n";
  EXPECT_LT(check.error, 0.35);
  EXPECT_GT(check.unwarped, 5.0 * check.error);
}

TEST(SyntheticVideo, DisparityIsUnknownOnlyWhereTheMatchLeavesTheRightImage) {
  const SyntheticVideo video(small_options());
  const SynthFrame frame = video.render(0);
  const double fb = video.geometry().focal_px * video.options().baseline_mm;
  double low = 1e9, high = 0.0;
  for (int y = 0; y < frame.disparity.rows; ++y) {
    for (int x = 0; x < frame.disparity.cols; ++x) {
      const float d = frame.disparity.at<float>(y, x);
      if (d > 0.0f) {
        ASSERT_GE(x - d, 0.0f) << "at " << x << "," << y;
        low = std::min(low, static_cast<double>(d));
        high = std::max(high, static_cast<double>(d));
      } else {
        ASSERT_LT(x, 60) << "unknown disparity far from the left border at " << x << "," << y;
      }
    }
  }
  std::cout << "disparity range " << low << " .. " << high << " px (depth " << fb / high << " .. "
            << fb / low << " mm)\n";
  // Depth stays in the surface's range give or take the camera's approach and swing.
  EXPECT_GT(low, fb / (video.options().max_depth_mm + 15.0));
  EXPECT_LT(high, fb / (video.options().min_depth_mm - 15.0));
  EXPECT_GT(high - low, 5.0) << "the scene has depth relief";
}

TEST(SyntheticVideo, HighlightsMoveBetweenViews) {
  SynthOptions options = small_options();
  const SynthFrame frame = SyntheticVideo(options).render(0);
  const cv::Mat highlighted = (frame.disparity > 0) & (frame.highlight != 0);
  ASSERT_GT(cv::countNonZero(highlighted), 50);
  const cv::Mat warped = sample_shifted(frame.right, -frame.disparity, cv::Mat());
  const double on_highlights = mean_abs_difference(frame.left, warped, highlighted);
  const double elsewhere = disparity_warp(frame).error;
  EXPECT_GT(on_highlights, 10.0 * elsewhere) << "highlights look the same from both cameras";
  options.highlight_strength = 0.0;
  const SynthFrame matte = SyntheticVideo(options).render(0);
  EXPECT_EQ(cv::countNonZero(matte.highlight), 0);
  // Outside the mask, highlights add at most 2 grey levels (plus rounding).
  EXPECT_LE(cv::norm(matte.left, frame.left, cv::NORM_INF, frame.highlight == 0), 3.0);
  EXPECT_GT(cv::norm(matte.left, frame.left, cv::NORM_INF, frame.highlight), 50.0);
}

// Mean |image - image blurred|: the energy of the fine texture, grey levels.
double fine_detail(const cv::Mat& bgr) {
  cv::Mat grey, blurred;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, blurred, cv::Size(), 3.0);
  return cv::mean(cv::abs(grey - blurred))[0];
}

TEST(SyntheticVideo, LowTextureFractionFlattensTheTexture) {
  SynthOptions options = small_options();
  options.highlight_strength = 0.0;
  options.low_texture_fraction = 0.0;
  const double textured = fine_detail(SyntheticVideo(options).render(0).left);
  options.low_texture_fraction = 1.0;
  const double flat = fine_detail(SyntheticVideo(options).render(0).left);
  std::cout << "fine detail: textured " << textured << ", flat " << flat << "\n";
  EXPECT_LT(flat, 0.3 * textured);
}

TEST(SyntheticVideo, SameSeedRendersIdenticalFramesAndAnotherSeedOthers) {
  SynthOptions options = small_options();
  options.width = 48;
  options.height = 32;
  const SynthFrame a = SyntheticVideo(options).render(1);
  const SynthFrame b = SyntheticVideo(options).render(1);
  options.seed += 1;
  const SynthFrame c = SyntheticVideo(options).render(1);
  EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.disparity, b.disparity, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.flow, b.flow, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.left, c.left, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(a.disparity, c.disparity, cv::NORM_L1), 0.0);
}

TEST(SyntheticVideo, LastFrameHasNoFlowAndOthersAreRejected) {
  const SyntheticVideo video(small_options());
  EXPECT_TRUE(video.render(2).flow.empty());
  EXPECT_EQ(video.render(1).flow.type(), CV_32FC2);
  EXPECT_THROW(video.render(3), std::out_of_range);
  EXPECT_THROW(video.render(-1), std::out_of_range);
}

TEST(SyntheticVideo, GeometryFollowsTheRectifiedConventions) {
  SynthOptions options = small_options();
  options.fov_deg = 60.0;
  options.baseline_mm = 5.0;
  const SyntheticVideo video(options);
  const StereoGeometry geometry = video.geometry();
  EXPECT_NEAR(geometry.focal_px, 80.0 / std::tan(30.0 * CV_PI / 180.0), 1e-9);
  EXPECT_EQ(geometry.baseline, 5.0);
  EXPECT_EQ(geometry.units, "mm");
  const StereoGeometry from_q = geometry_from_q(geometry.Q);
  EXPECT_NEAR(from_q.focal_px, geometry.focal_px, 1e-9);
  EXPECT_NEAR(from_q.baseline, 5.0, 1e-9);
  const cv::Mat k = video.camera_matrix();
  EXPECT_EQ(k.at<double>(0, 2), 79.5);
  EXPECT_EQ(k.at<double>(1, 2), 63.5);
  // Disparity 10 px at the image centre reprojects to depth f B / 10, on the optical axis.
  cv::Mat disparity(options.height, options.width, CV_32FC1, cv::Scalar(10.0f));
  const cv::Vec3f point = reproject_to_3d(disparity, geometry.Q).at<cv::Vec3f>(64, 80);
  EXPECT_NEAR(point[2], geometry.focal_px * 5.0 / 10.0, 1e-3);
}

TEST(SyntheticVideo, SequenceHandsOutFramesWithGroundTruth) {
  const SequencePtr sequence = open_synthetic_sequence(small_options());
  ASSERT_EQ(sequence->size(), 3u);
  EXPECT_EQ(sequence->name(), "synthetic");
  EXPECT_EQ(sequence->image_size(), cv::Size(160, 128));
  ASSERT_TRUE(sequence->geometry().has_value());
  const StereoFrame frame = sequence->read(1);
  EXPECT_EQ(frame.index, 1u);
  EXPECT_EQ(frame.name, "frame_000001");
  const SynthFrame expected = SyntheticVideo(small_options()).render(1);
  EXPECT_EQ(cv::norm(frame.disparity, expected.disparity, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.flow, expected.flow, cv::NORM_INF), 0.0);
  EXPECT_THROW(sequence->read(3), std::out_of_range);
}

TEST(SynthOptions, BadOptionsAreRejectedWithOneLineNamingTheOption) {
  const std::vector<std::pair<std::function<void(SynthOptions&)>, std::string>> cases = {
      {[](SynthOptions& o) { o.width = 8; }, "width must be in [16, 8192]"},
      {[](SynthOptions& o) { o.height = 100000; }, "height must be in [16, 8192]"},
      {[](SynthOptions& o) { o.frames = 0; }, "frames must be in [1, 100000]"},
      {[](SynthOptions& o) { o.baseline_mm = -1; }, "baseline_mm must be finite and in (0"},
      {[](SynthOptions& o) { o.baseline_mm = 50; }, "baseline_mm must be"},
      {[](SynthOptions& o) { o.focal_px = -3; }, "focal_px must be 0 (from fov_deg) or in"},
      {[](SynthOptions& o) { o.focal_px = 20; }, "focal_px must be large enough"},
      {[](SynthOptions& o) { o.fov_deg = 170; }, "fov_deg must be in [5, 120]"},
      {[](SynthOptions& o) { o.min_depth_mm = 0; }, "min_depth_mm must be finite"},
      {[](SynthOptions& o) { o.max_depth_mm = 30; }, "max_depth_mm must be finite and in"},
      {[](SynthOptions& o) { o.max_depth_mm = NAN; }, "max_depth_mm must be"},
      {[](SynthOptions& o) { o.camera_speed_mm = 11; }, "camera_speed_mm must be in [0"},
      {[](SynthOptions& o) { o.camera_rotation_deg = -1; }, "camera_rotation_deg must be in"},
      {[](SynthOptions& o) { o.deformation_mm = 100; }, "deformation_mm must be in"},
      {[](SynthOptions& o) { o.deformation_period = 1; }, "deformation_period must be in"},
      {[](SynthOptions& o) { o.highlight_strength = INFINITY; }, "highlight_strength must be"},
      {[](SynthOptions& o) { o.low_texture_fraction = 1.5; }, "low_texture_fraction must be"},
  };
  for (const auto& [change, rule] : cases) {
    SynthOptions options;
    change(options);
    try {
      SyntheticVideo video(options);
      ADD_FAILURE() << "accepted, expected: " << rule;
    } catch (const std::invalid_argument& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find("synth option " + rule), std::string::npos) << message;
      EXPECT_NE(message.find(", got "), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
  EXPECT_NO_THROW(validate_synth_options(SynthOptions{}));
}

}  // namespace
}  // namespace tistsl::stages
