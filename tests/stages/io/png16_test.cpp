#include "stages/io/png16.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::file_names;
using tistsl::testing::read_file;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

// Multiples of 1/256 px, every value distinct, so the round trip is exact and order-sensitive.
cv::Mat exact_disparity(int rows, int cols) {
  cv::Mat disparity(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) disparity.at<float>(y, x) = (1 + 37 * y + x) / 256.0f;
  }
  return disparity;
}

TEST(Png16, RoundTripIsExactForMultiplesOfTheScale) {
  const std::string path = scratch_dir("png16") + "/d.png";
  const cv::Mat disparity = exact_disparity(5, 9);
  write_png16_disparity(path, disparity);
  const cv::Mat read = read_png16_disparity(path);
  ASSERT_EQ(read.type(), CV_32FC1);
  EXPECT_EQ(cv::norm(read, disparity, cv::NORM_INF), 0.0);
}

TEST(Png16, WriteRoundsClampsAndMarksUnknownAsZero) {
  const std::string path = scratch_dir("png16") + "/d.png";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const cv::Mat disparity =
      (cv::Mat_<float>(1, 8) << 10.001f, 10.003f, 300.0f, -1.0f, 0.0f, nan, inf, 0.001f);
  write_png16_disparity(path, disparity);
  const cv::Mat stored = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(stored.type(), CV_16UC1);
  const std::vector<uint16_t> expected = {2560, 2561, 65535, 0, 0, 0, 0, 0};
  for (int x = 0; x < 8; ++x) EXPECT_EQ(stored.at<uint16_t>(0, x), expected[x]) << "x = " << x;
  EXPECT_FLOAT_EQ(read_png16_disparity(path).at<float>(0, 2), 65535.0f / 256.0f);
}

TEST(Png16, CustomScaleRoundTrips) {
  const std::string path = scratch_dir("png16") + "/d.png";
  const cv::Mat disparity = (cv::Mat_<float>(1, 3) << 0.25f, 1.0f, 100.5f);
  write_png16_disparity(path, disparity, 4.0);
  EXPECT_EQ(cv::imread(path, cv::IMREAD_UNCHANGED).at<uint16_t>(0, 2), 402);
  EXPECT_EQ(cv::norm(read_png16_disparity(path, 4.0), disparity, cv::NORM_INF), 0.0);
}

TEST(Png16, ScaledReadAcceptsEightBitPngAndPgm) {
  const std::string dir = scratch_dir("png16");
  const cv::Mat stored = (cv::Mat_<uint8_t>(1, 3) << 0, 4, 255);
  ASSERT_TRUE(cv::imwrite(dir + "/d.png", stored));
  ASSERT_TRUE(cv::imwrite(dir + "/d.pgm", stored));
  const cv::Mat expected = (cv::Mat_<float>(1, 3) << 0.0f, 1.0f, 63.75f);
  EXPECT_EQ(cv::norm(read_scaled_disparity(dir + "/d.png", 4.0), expected, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(read_scaled_disparity(dir + "/d.pgm", 4.0), expected, cv::NORM_INF), 0.0);
  expect_rejected([&] { read_png16_disparity(dir + "/d.png"); }, dir + "/d.png",
                  "must hold 16-bit samples");
}

TEST(Png16, WriteLeavesNoTemporaryFiles) {
  const std::string dir = scratch_dir("png16");
  write_png16_disparity(dir + "/d.png", exact_disparity(3, 3));
  write_png16_disparity(dir + "/d.png", exact_disparity(2, 2));
  EXPECT_EQ(file_names(dir), std::vector<std::string>{"d.png"});
  EXPECT_EQ(read_png16_disparity(dir + "/d.png").rows, 2);
}

TEST(Png16, RejectsBadArguments) {
  const std::string path = scratch_dir("png16") + "/d.png";
  EXPECT_THROW(write_png16_disparity(path, cv::Mat(2, 2, CV_8UC1, cv::Scalar(1))),
               std::invalid_argument);
  EXPECT_THROW(write_png16_disparity(path, cv::Mat(2, 2, CV_32FC2, cv::Scalar(1))),
               std::invalid_argument);
  EXPECT_THROW(write_png16_disparity(path, cv::Mat()), std::invalid_argument);
  for (double scale : {0.0, -256.0, std::nan("")}) {
    EXPECT_THROW(write_png16_disparity(path, exact_disparity(2, 2), scale), std::invalid_argument);
    EXPECT_THROW(read_scaled_disparity(path, scale), std::invalid_argument);
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Png16, WriteIntoMissingDirectoryNamesThePath) {
  const std::string path = scratch_dir("png16") + "/missing/d.png";
  expect_rejected([&] { write_png16_disparity(path, exact_disparity(2, 2)); }, path,
                  "cannot create");
}

TEST(Png16, RejectsMissingTruncatedAndMultiChannelFiles) {
  const std::string dir = scratch_dir("png16");
  expect_rejected([&] { read_png16_disparity(dir + "/absent.png"); }, dir + "/absent.png",
                  "cannot open file");
  write_png16_disparity(dir + "/full.png", exact_disparity(40, 40));
  const std::string bytes = read_file(dir + "/full.png");
  write_file(dir + "/short.png", bytes.substr(0, bytes.size() / 2));
  expect_rejected([&] { read_png16_disparity(dir + "/short.png"); }, dir + "/short.png",
                  "cannot decode");
  ASSERT_TRUE(cv::imwrite(dir + "/rgb.png", cv::Mat(2, 2, CV_16UC3, cv::Scalar(1, 2, 3))));
  expect_rejected([&] { read_scaled_disparity(dir + "/rgb.png", 256.0); }, dir + "/rgb.png",
                  "must have one channel, got 3");
}

}  // namespace
}  // namespace tistsl::stages
