#include "stages/io/disparity_color.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

cv::Vec3b colormap_entry(int index, int colormap) {
  cv::Mat one(1, 1, CV_8UC1, cv::Scalar(index));
  cv::Mat color;
  cv::applyColorMap(one, color, colormap);
  return color.at<cv::Vec3b>(0, 0);
}

std::string invalid_argument_of(float min_disp, float max_disp) {
  try {
    colorize_disparity(cv::Mat(2, 2, CV_32FC1, cv::Scalar(1)), min_disp, max_disp);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DisparityColor, UnknownPixelsAreBlack) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const cv::Mat disparity = (cv::Mat_<float>(1, 5) << 0.0f, -3.0f, nan, inf, 10.0f);
  const cv::Mat color = colorize_disparity(disparity, 0.0f, 20.0f);
  ASSERT_EQ(color.type(), CV_8UC3);
  for (int x = 0; x < 4; ++x) EXPECT_EQ(color.at<cv::Vec3b>(0, x), cv::Vec3b(0, 0, 0)) << x;
  EXPECT_NE(color.at<cv::Vec3b>(0, 4), cv::Vec3b(0, 0, 0));
}

TEST(DisparityColor, RangeEndsMapToColormapEnds) {
  const cv::Mat disparity = (cv::Mat_<float>(1, 4) << 5.0f, 50.0f, 1.0f, 80.0f);
  for (int colormap : {cv::COLORMAP_JET, cv::COLORMAP_MAGMA}) {
    const cv::Mat color = colorize_disparity(disparity, 5.0f, 50.0f, colormap);
    EXPECT_EQ(color.at<cv::Vec3b>(0, 0), colormap_entry(0, colormap));
    EXPECT_EQ(color.at<cv::Vec3b>(0, 1), colormap_entry(255, colormap));
    EXPECT_EQ(color.at<cv::Vec3b>(0, 2), colormap_entry(0, colormap)) << "clamped below";
    EXPECT_EQ(color.at<cv::Vec3b>(0, 3), colormap_entry(255, colormap)) << "clamped above";
  }
}

TEST(DisparityColor, JetIsBgrBlueAtLowRedAtHigh) {
  const cv::Mat disparity = (cv::Mat_<float>(1, 2) << 1.0f, 2.0f);
  const cv::Mat color = colorize_disparity(disparity, 1.0f, 2.0f);
  const cv::Vec3b low = color.at<cv::Vec3b>(0, 0);
  const cv::Vec3b high = color.at<cv::Vec3b>(0, 1);
  EXPECT_GT(low[0], low[2]);
  EXPECT_GT(high[2], high[0]);
}

TEST(DisparityColor, BadRangeThrowsNamingTheRule) {
  const std::string rule = "max_disp must be > min_disp";
  EXPECT_NE(invalid_argument_of(5.0f, 5.0f).find(rule), std::string::npos);
  EXPECT_NE(invalid_argument_of(6.0f, 5.0f).find(rule), std::string::npos);
  EXPECT_NE(invalid_argument_of(0.0f, std::numeric_limits<float>::infinity()).find(rule),
            std::string::npos);
  EXPECT_NE(invalid_argument_of(std::numeric_limits<float>::quiet_NaN(), 1.0f).find(rule),
            std::string::npos);
}

TEST(DisparityColor, RejectsWrongInputType) {
  EXPECT_THROW(colorize_disparity(cv::Mat(2, 2, CV_8UC1), 0.0f, 1.0f), std::invalid_argument);
  EXPECT_THROW(colorize_disparity(cv::Mat(), 0.0f, 1.0f), std::invalid_argument);
  EXPECT_THROW(disparity_range(cv::Mat(2, 2, CV_64FC1)), std::invalid_argument);
}

TEST(DisparityRange, UsesPercentilesOfValidPixels) {
  cv::Mat disparity(1, 200, CV_32FC1);
  for (int x = 0; x < 100; ++x) disparity.at<float>(0, x) = static_cast<float>(x + 1);
  for (int x = 100; x < 200; ++x) disparity.at<float>(0, x) = 0.0f;
  disparity.at<float>(0, 150) = std::numeric_limits<float>::infinity();
  disparity.at<float>(0, 99) = 1e6f;
  const auto [low, high] = disparity_range(disparity);
  EXPECT_EQ(low, 1.0f);
  EXPECT_EQ(high, 99.0f) << "the outlier above the 99th percentile is ignored";
}

TEST(DisparityRange, ConstantAndEmptyMapsStayUsable) {
  const auto [low, high] = disparity_range(cv::Mat(3, 3, CV_32FC1, cv::Scalar(7)));
  EXPECT_EQ(low, 6.5f);
  EXPECT_EQ(high, 7.5f);
  const auto [none_low, none_high] = disparity_range(cv::Mat(3, 3, CV_32FC1, cv::Scalar(0)));
  EXPECT_EQ(none_low, 0.0f);
  EXPECT_EQ(none_high, 1.0f);
}

TEST(WritePngAtomic, WritesReadableImageAndNoTemporary) {
  const std::string dir = tistsl::testing::scratch_dir("png");
  const cv::Mat image(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));
  write_png_atomic(dir + "/frame.png", image);
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
  EXPECT_EQ(names, std::vector<std::string>{"frame.png"});
  const cv::Mat read = cv::imread(dir + "/frame.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(cv::norm(read, image, cv::NORM_INF), 0.0);
}

TEST(WritePngAtomic, FailureThrowsNamingThePath) {
  const std::string path = tistsl::testing::scratch_dir("png") + "/missing/frame.png";
  try {
    write_png_atomic(path, cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)));
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(write_png_atomic(path, cv::Mat()), std::runtime_error);
}

}  // namespace
}  // namespace tistsl::stages
