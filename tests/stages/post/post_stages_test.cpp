#include "stages/post/post_stages.h"

#include <gtest/gtest.h>

namespace tistsl::stages {
namespace {

FrameResult frame_with(float disparity, int rows = 6, int cols = 8) {
  FrameResult r;
  r.frame.name = "f";
  r.frame.left = cv::Mat(rows, cols, CV_8UC3, cv::Scalar(10, 20, 30));
  r.frame.right = r.frame.left.clone();
  r.disparity = cv::Mat(rows, cols, CV_32FC1, cv::Scalar(disparity));
  return r;
}

SequenceInfo calibrated(double focal_px, double baseline) {
  SequenceInfo info;
  StereoGeometry g;
  g.focal_px = focal_px;
  g.baseline = baseline;
  info.geometry = g;
  return info;
}

TEST(DepthStage, ComputesDepthFromTheSequenceGeometry) {
  auto stage = create_depth_stage();
  EXPECT_EQ(stage->concurrency(), Concurrency::kParallel);
  stage->begin(calibrated(100.0, 5.0));
  FrameResult r = frame_with(10.0f);
  r.disparity.at<float>(0, 0) = 0.0f;  // unknown stays unknown
  const FrameResult out = stage->process(r);
  ASSERT_EQ(out.depth.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(out.depth.at<float>(1, 1), 50.0f);  // 100 px * 5 mm / 10 px
  EXPECT_EQ(out.depth.at<float>(0, 0), 0.0f);
}

TEST(DepthStage, PassesUncalibratedFramesUnchanged) {
  auto stage = create_depth_stage();
  stage->begin(SequenceInfo{});
  EXPECT_TRUE(stage->process(frame_with(10.0f)).depth.empty());
}

TEST(Visualisation, PanelsSideBySide) {
  const FrameResult r = frame_with(3.0f);
  const cv::Mat two = compose_visualisation(r.frame.left, r.disparity, cv::Mat(), {0.0f, 4.0f});
  EXPECT_EQ(two.size(), cv::Size(16, 6));
  EXPECT_EQ(two.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  const cv::Mat confidence(6, 8, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat three = compose_visualisation(r.frame.left, r.disparity, confidence, {0.0f, 4.0f});
  EXPECT_EQ(three.size(), cv::Size(24, 6));
  EXPECT_EQ(three.at<cv::Vec3b>(2, 20), cv::Vec3b(255, 255, 255));
}

TEST(Visualisation, TheFirstFrameFixesTheColourRange) {
  auto stage = create_visualisation_stage({});
  EXPECT_EQ(stage->concurrency(), Concurrency::kSerial);
  stage->begin(SequenceInfo{});
  FrameResult first = frame_with(2.0f);
  first.disparity.colRange(0, 4).setTo(6.0f);  // range 2..6
  FrameResult second = frame_with(4.0f);
  second.disparity.at<float>(0, 0) = 6.0f;
  const cv::Mat a = stage->process(first).vis, b = stage->process(second).vis;
  // The same disparity (6 px) has the same colour in both frames although frame 2's own range
  // would be different.
  EXPECT_EQ(a.at<cv::Vec3b>(0, 8), b.at<cv::Vec3b>(0, 8));
  EXPECT_NE(b.at<cv::Vec3b>(1, 8), b.at<cv::Vec3b>(0, 8));
}

TEST(Visualisation, RejectsMismatchedInputsAndRanges) {
  const FrameResult r = frame_with(3.0f);
  EXPECT_THROW(compose_visualisation(r.frame.left, cv::Mat(5, 8, CV_32FC1), cv::Mat(), {0, 1}),
               std::invalid_argument);
  EXPECT_THROW(compose_visualisation(r.frame.left, r.disparity, cv::Mat(6, 8, CV_8UC1), {0, 1}),
               std::invalid_argument);
  EXPECT_THROW(create_visualisation_stage({5.0f, 1.0f}), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
