#include "stages/io/flo.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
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

cv::Mat flow_pattern(int rows, int cols) {
  cv::Mat flow(rows, cols, CV_32FC2);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) flow.at<cv::Vec2f>(y, x) = cv::Vec2f(x + 0.5f, -100.25f * y);
  }
  return flow;
}

std::string flo_bytes(float magic, int32_t width, int32_t height, const std::vector<float>& data) {
  std::string bytes;
  append_little_endian(bytes, magic);
  append_little_endian(bytes, width);
  append_little_endian(bytes, height);
  for (float v : data) append_little_endian(bytes, v);
  return bytes;
}

TEST(Flo, RoundTripKeepsValuesAndOrder) {
  const std::string path = scratch_dir("flo") + "/f.flo";
  const cv::Mat flow = flow_pattern(4, 6);
  write_flo(path, flow);
  const cv::Mat read = read_flo(path);
  ASSERT_EQ(read.type(), CV_32FC2);
  ASSERT_EQ(read.size(), flow.size());
  EXPECT_EQ(cv::norm(read, flow, cv::NORM_INF), 0.0);
}

TEST(Flo, WritesMiddleburyLayout) {
  const std::string path = scratch_dir("flo") + "/f.flo";
  const cv::Mat flow = (cv::Mat_<cv::Vec2f>(2, 1) << cv::Vec2f(1, 2), cv::Vec2f(3, 4));
  write_flo(path, flow);
  const std::string bytes = read_file(path);
  EXPECT_EQ(bytes.substr(0, 4), "PIEH");
  EXPECT_EQ(bytes, flo_bytes(202021.25f, 1, 2, {1, 2, 3, 4}));
}

TEST(Flo, ReadsHandWrittenFileRowMajor) {
  const std::string path = scratch_dir("flo") + "/f.flo";
  write_file(path, flo_bytes(202021.25f, 2, 2, {1, 2, 3, 4, 5, 6, 7, 8}));
  const cv::Mat flow = read_flo(path);
  EXPECT_EQ(flow.at<cv::Vec2f>(0, 1), cv::Vec2f(3, 4));
  EXPECT_EQ(flow.at<cv::Vec2f>(1, 0), cv::Vec2f(5, 6));
}

TEST(Flo, ParsesBytesInMemoryAsTheFileReaderDoes) {
  const std::string bytes = flo_bytes(202021.25f, 2, 1, {1.5f, -2.0f, 3.0f, 1e10f});
  const std::string path = scratch_dir("flo") + "/same.flo";
  write_file(path, bytes);
  EXPECT_EQ(cv::norm(parse_flo(bytes, "in memory"), read_flo(path), cv::NORM_INF), 0.0);
  expect_rejected([&] { parse_flo(bytes + "x", "flow in memory"); }, "FLO 'flow in memory'",
                  "(trailing bytes)");
}

TEST(Flo, WriteOfRoiIsExactAndLeavesNoTemporaryFiles) {
  const std::string dir = scratch_dir("flo");
  const cv::Mat roi = flow_pattern(6, 8)(cv::Rect(1, 2, 5, 3));
  write_flo(dir + "/f.flo", flow_pattern(2, 2));
  write_flo(dir + "/f.flo", roi);
  EXPECT_EQ(file_names(dir), std::vector<std::string>{"f.flo"});
  EXPECT_EQ(cv::norm(read_flo(dir + "/f.flo"), roi, cv::NORM_INF), 0.0);
}

TEST(Flo, WriteRejectsOtherTypes) {
  const std::string path = scratch_dir("flo") + "/f.flo";
  EXPECT_THROW(write_flo(path, cv::Mat(2, 2, CV_32FC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(write_flo(path, cv::Mat(2, 2, CV_64FC2, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(write_flo(path, cv::Mat()), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Flo, RejectsMissingFileAndShortHeader) {
  const std::string dir = scratch_dir("flo");
  expect_rejected([&] { read_flo(dir + "/absent.flo"); }, dir + "/absent.flo", "cannot open");
  write_file(dir + "/short.flo", "PIEH\x01");
  expect_rejected([&] { read_flo(dir + "/short.flo"); }, dir + "/short.flo",
                  "header must be 12 bytes");
}

TEST(Flo, RejectsBadMagic) {
  const std::string path = scratch_dir("flo") + "/f.flo";
  write_file(path, flo_bytes(202021.0f, 1, 1, {1, 2}));
  expect_rejected([&] { read_flo(path); }, path, "bad magic");
}

TEST(Flo, RejectsBadSizes) {
  const std::string dir = scratch_dir("flo");
  const std::vector<std::pair<int32_t, int32_t>> sizes = {
      {0, 1}, {1, -5}, {100001, 1}, {INT32_MIN, 1}, {1, INT32_MAX}};
  for (const auto& [width, height] : sizes) {
    write_file(dir + "/f.flo", flo_bytes(202021.25f, width, height, {}));
    expect_rejected([&] { read_flo(dir + "/f.flo"); }, dir + "/f.flo", "must be in 1..100000");
  }
}

TEST(Flo, RejectsAbsurdSizeWithoutAllocating) {
  const std::string path = scratch_dir("flo") + "/f.flo";
  write_file(path, flo_bytes(202021.25f, 100000, 100000, {1, 2}));
  expect_rejected([&] { read_flo(path); }, path, "(truncated)");
}

TEST(Flo, RejectsTruncatedDataAndTrailingBytes) {
  const std::string dir = scratch_dir("flo");
  write_file(dir + "/short.flo", flo_bytes(202021.25f, 2, 1, {1, 2, 3}));
  expect_rejected([&] { read_flo(dir + "/short.flo"); }, dir + "/short.flo",
                  "expected 16 data bytes for 2x1, found 12 (truncated)");
  write_file(dir + "/long.flo", flo_bytes(202021.25f, 1, 1, {1, 2, 3}));
  expect_rejected([&] { read_flo(dir + "/long.flo"); }, dir + "/long.flo", "(trailing bytes)");
}

}  // namespace
}  // namespace tistsl::stages
