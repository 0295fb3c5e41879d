// Temporal profiles, error maps and line plots.
#include "stages/eval/pictures.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace tistsl::stages {
namespace {

// Frame t holds value 10 * t + row at every pixel of a row (CV_32FC1, 4 rows x 5 columns).
std::vector<cv::Mat> ramp_frames(int count) {
  std::vector<cv::Mat> frames;
  for (int t = 0; t < count; ++t) {
    cv::Mat frame(4, 5, CV_32FC1);
    for (int y = 0; y < 4; ++y) frame.row(y).setTo(10.0f * t + y);
    frame.col(2) += 100.0f;
    frames.push_back(frame);
  }
  return frames;
}

TEST(TemporalProfile, StacksRowsDownAndColumnsRight) {
  const std::vector<cv::Mat> frames = ramp_frames(3);
  const cv::Mat rows = temporal_profile(frames, {ProfileAxis::kRow, 1}, 2);
  ASSERT_EQ(rows.size(), cv::Size(5, 6));  // 3 frames x 2 pixels each, width 5
  EXPECT_FLOAT_EQ(rows.at<float>(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(rows.at<float>(1, 0), 1.0f);
  EXPECT_FLOAT_EQ(rows.at<float>(5, 0), 21.0f);
  EXPECT_FLOAT_EQ(rows.at<float>(5, 2), 121.0f);
  const cv::Mat columns = temporal_profile(frames, {ProfileAxis::kColumn, -1});  // middle: 2
  ASSERT_EQ(columns.size(), cv::Size(3, 4));
  EXPECT_FLOAT_EQ(columns.at<float>(3, 2), 123.0f);  // row 3 of frame 2, column 2
}

TEST(TemporalProfile, RejectsBadInputs) {
  std::vector<cv::Mat> frames = ramp_frames(2);
  EXPECT_THROW(temporal_profile({}, {}), std::invalid_argument);
  EXPECT_THROW(temporal_profile(frames, {ProfileAxis::kRow, 4}), std::invalid_argument);
  EXPECT_THROW(temporal_profile(frames, {ProfileAxis::kRow, 0}, 0), std::invalid_argument);
  frames[1] = cv::Mat(3, 5, CV_32FC1, cv::Scalar(0));
  EXPECT_THROW(temporal_profile(frames, {}), std::invalid_argument);
}

TEST(MarkProfileLine, DrawsAGreenLine) {
  const cv::Mat image(6, 8, CV_8UC3, cv::Scalar(10, 10, 10));
  const cv::Mat marked = mark_profile_line(image, {ProfileAxis::kColumn, 3});
  EXPECT_EQ(marked.at<cv::Vec3b>(5, 3), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(marked.at<cv::Vec3b>(5, 4), cv::Vec3b(10, 10, 10));
  EXPECT_EQ(image.at<cv::Vec3b>(5, 3), cv::Vec3b(10, 10, 10));  // the input is untouched
}

TEST(ErrorMap, UnknownGroundTruthIsBlackAndErrorsSaturate) {
  const cv::Mat gt = (cv::Mat_<float>(1, 4) << 10, 0, 10, 250);
  const cv::Mat pred = (cv::Mat_<float>(1, 4) << 10, 10, 30, 10);
  const cv::Mat map = error_map(pred, gt, 5.0f);
  ASSERT_EQ(map.type(), CV_8UC3);
  EXPECT_EQ(map.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(map.at<cv::Vec3b>(0, 3), cv::Vec3b(0, 0, 0));
  EXPECT_NE(map.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));  // zero error: Jet's dark blue
  EXPECT_NE(map.at<cv::Vec3b>(0, 0), map.at<cv::Vec3b>(0, 2));
  EXPECT_GT(map.at<cv::Vec3b>(0, 2)[2], 100);  // saturated: Jet's red end
  EXPECT_THROW(error_map(pred, gt, 0.0f), std::invalid_argument);
  EXPECT_THROW(error_map(pred, gt.colRange(0, 2)), std::invalid_argument);
}

TEST(LinePlot, DrawsEverySeriesInItsColour) {
  PlotSeries a{"a", {1.0, 2.0, NAN, 4.0}, cv::Scalar(255, 0, 0)};
  PlotSeries b{"b", {3.0, 3.0}, cv::Scalar(0, 0, 255)};
  PlotOptions options;
  options.title = "TEPE";
  const cv::Mat plot = line_plot({a, b}, options);
  ASSERT_EQ(plot.size(), options.size);
  const auto count = [&](const cv::Scalar& color) {
    cv::Mat mask;
    cv::inRange(plot, color, color, mask);
    return cv::countNonZero(mask);
  };
  EXPECT_GT(count(a.color), 20);
  EXPECT_GT(count(b.color), 20);
  EXPECT_THROW(line_plot({}, options), std::invalid_argument);
  EXPECT_THROW(line_plot({PlotSeries{"nan", {NAN}}}, options), std::invalid_argument);
  options.size = cv::Size(100, 50);
  EXPECT_THROW(line_plot({a}, options), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
