#include "stages/io/float_tiff.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/io/binary_file.h"
#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::file_names;
using tistsl::testing::read_file;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

cv::Mat pattern(int rows, int cols, int channels) {
  cv::Mat image(rows, cols, CV_32FC(channels));
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      for (int c = 0; c < channels; ++c) {
        image.ptr<float>(y)[x * channels + c] = 1000.1f * y + 10.3f * x + c + 0.1f;
      }
    }
  }
  return image;
}

void append_entry(std::string& out, uint16_t tag, uint16_t type, uint32_t count, uint32_t value) {
  append_little_endian(out, tag);
  append_little_endian(out, type);
  append_little_endian(out, count);
  append_little_endian(out, value);
}

// An uncompressed little-endian float32 TIFF built byte by byte, as tifffile writes an (H, W, C)
// array: RGB photometric for 3 samples, samples in the order of `samples` (pixel-interleaved).
std::string float_tiff_bytes(int width, int height, int channels,
                             const std::vector<float>& samples) {
  constexpr uint16_t kShort = 3;
  constexpr uint16_t kLong = 4;
  constexpr uint32_t kEntries = 11;
  const uint32_t arrays = 8 + 2 + kEntries * 12 + 4;
  const uint32_t data = arrays + 12;
  std::string out("II*\0", 4);
  append_little_endian(out, static_cast<uint32_t>(8));
  append_little_endian(out, static_cast<uint16_t>(kEntries));
  append_entry(out, 256, kLong, 1, width);
  append_entry(out, 257, kLong, 1, height);
  append_entry(out, 258, kShort, channels, channels == 1 ? 32 : arrays);
  append_entry(out, 259, kShort, 1, 1);                      // no compression
  append_entry(out, 262, kShort, 1, channels == 1 ? 1 : 2);  // black is zero / RGB
  append_entry(out, 273, kLong, 1, data);
  append_entry(out, 277, kShort, 1, channels);
  append_entry(out, 278, kLong, 1, height);
  append_entry(out, 279, kLong, 1, static_cast<uint32_t>(samples.size() * 4));
  append_entry(out, 284, kShort, 1, 1);                                      // pixel-interleaved
  append_entry(out, 339, kShort, channels, channels == 1 ? 3 : arrays + 6);  // IEEE float
  append_little_endian(out, static_cast<uint32_t>(0));
  for (int c = 0; c < 3; ++c) append_little_endian(out, static_cast<uint16_t>(32));
  for (int c = 0; c < 3; ++c) append_little_endian(out, static_cast<uint16_t>(3));
  for (float v : samples) append_little_endian(out, v);
  return out;
}

void expect_identical(const cv::Mat& a, const cv::Mat& b) {
  ASSERT_EQ(a.type(), b.type());
  ASSERT_EQ(a.size(), b.size());
  const size_t row_bytes = a.cols * a.elemSize();
  for (int y = 0; y < a.rows; ++y) EXPECT_EQ(std::memcmp(a.ptr(y), b.ptr(y), row_bytes), 0);
}

TEST(FloatTiff, RoundTripSingleChannelKeepsNanAndInf) {
  const std::string path = scratch_dir("float_tiff") + "/d.tiff";
  cv::Mat image = pattern(4, 5, 1);
  image.at<float>(1, 2) = std::numeric_limits<float>::quiet_NaN();
  image.at<float>(3, 4) = std::numeric_limits<float>::infinity();
  write_float_tiff(path, image);
  expect_identical(read_float_tiff(path), image);
}

// OpenCV 4.6 would write 3-channel float as lossy LogLuv without an explicit compression.
TEST(FloatTiff, RoundTripThreeChannelsIsLossless) {
  const std::string path = scratch_dir("float_tiff") + "/xyz.tiff";
  cv::Mat image = pattern(3, 7, 3);
  image.at<cv::Vec3f>(2, 6)[1] = std::numeric_limits<float>::quiet_NaN();
  write_float_tiff(path, image);
  expect_identical(read_float_tiff(path), image);
}

TEST(FloatTiff, ThreeSampleFileReadsWithChannelsReversed) {
  const std::string path = scratch_dir("float_tiff") + "/xyz.tiff";
  write_file(path, float_tiff_bytes(2, 1, 3, {1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f}));
  const cv::Mat image = read_float_tiff(path);
  ASSERT_EQ(image.type(), CV_32FC3);
  EXPECT_EQ(image.at<cv::Vec3f>(0, 0), cv::Vec3f(3.0f, 2.0f, 1.0f));  // Z, Y, X
  EXPECT_EQ(image.at<cv::Vec3f>(0, 1), cv::Vec3f(6.0f, 5.0f, 4.0f));
}

TEST(FloatTiff, WriterStoresBgrMatrixAsRgbSamples) {
  const std::string path = scratch_dir("float_tiff") + "/bgr.tiff";
  write_float_tiff(path, cv::Mat(1, 1, CV_32FC3, cv::Scalar(1.0, 2.0, 3.0)));
  const std::string bytes = read_file(path);
  std::string rgb;
  for (float v : {3.0f, 2.0f, 1.0f}) append_little_endian(rgb, v);
  EXPECT_NE(bytes.find(rgb), std::string::npos);
}

TEST(FloatTiff, ReadsHandBuiltSingleChannelFile) {
  const std::string path = scratch_dir("float_tiff") + "/one.tiff";
  write_file(path, float_tiff_bytes(3, 2, 1, {1, 2, 3, 4, 5, 6}));
  const cv::Mat expected = (cv::Mat_<float>(2, 3) << 1, 2, 3, 4, 5, 6);
  expect_identical(read_float_tiff(path), expected);
}

TEST(FloatTiff, WriteLeavesNoTemporaryFiles) {
  const std::string dir = scratch_dir("float_tiff");
  write_float_tiff(dir + "/d.tiff", pattern(3, 3, 1));
  write_float_tiff(dir + "/d.tiff", pattern(2, 2, 3));
  EXPECT_EQ(file_names(dir), std::vector<std::string>{"d.tiff"});
  EXPECT_EQ(read_float_tiff(dir + "/d.tiff").type(), CV_32FC3);
}

TEST(FloatTiff, WriteRejectsOtherTypes) {
  const std::string path = scratch_dir("float_tiff") + "/bad.tiff";
  for (int type : {CV_8UC1, CV_32FC2, CV_32FC4, CV_64FC1}) {
    EXPECT_THROW(write_float_tiff(path, cv::Mat(2, 2, type, cv::Scalar::all(0))),
                 std::invalid_argument);
  }
  EXPECT_THROW(write_float_tiff(path, cv::Mat()), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(FloatTiff, RejectsMissingForeignTruncatedAndIntegerFiles) {
  const std::string dir = scratch_dir("float_tiff");
  expect_rejected([&] { read_float_tiff(dir + "/absent.tiff"); }, dir + "/absent.tiff",
                  "cannot open file");
  ASSERT_TRUE(cv::imwrite(dir + "/image.png", cv::Mat(2, 2, CV_8UC1, cv::Scalar(1))));
  expect_rejected([&] { read_float_tiff(dir + "/image.png"); }, dir + "/image.png",
                  "not a TIFF file");
  const std::string full = float_tiff_bytes(3, 2, 1, {1, 2, 3, 4, 5, 6});
  write_file(dir + "/short.tiff", full.substr(0, 60));
  expect_rejected([&] { read_float_tiff(dir + "/short.tiff"); }, dir + "/short.tiff",
                  "cannot decode");
  ASSERT_TRUE(cv::imwrite(dir + "/u16.tiff", cv::Mat(2, 2, CV_16UC1, cv::Scalar(1))));
  expect_rejected([&] { read_float_tiff(dir + "/u16.tiff"); }, dir + "/u16.tiff",
                  "must hold float32 samples in 1 or 3 channels, got CV_16UC1");
}

}  // namespace
}  // namespace tistsl::stages
