#include "stages/io/ply.h"

#include <gtest/gtest.h>

#include <filesystem>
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

PointCloud sample_cloud(bool with_confidence) {
  PointCloud cloud;
  for (int i = 0; i < 5; ++i) {
    cloud.points.emplace_back(i + 0.5f, -2.0f * i, 100.0f + i);
    cloud.colors.emplace_back(10 * i, 20 * i, 255 - i);
    if (with_confidence) cloud.confidence.push_back(0.2f * i);
  }
  return cloud;
}

void expect_same(const PointCloud& a, const PointCloud& b) {
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.confidence, b.confidence);
}

const std::string kHeader =
    "ply\nformat binary_little_endian 1.0\ncomment written by tistsl\nelement vertex 5\n"
    "property float x\nproperty float y\nproperty float z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n";

TEST(Ply, RoundTripWithoutConfidence) {
  const std::string path = scratch_dir("ply") + "/c.ply";
  write_ply(path, sample_cloud(false));
  expect_same(read_ply(path), sample_cloud(false));
}

TEST(Ply, RoundTripWithConfidence) {
  const std::string path = scratch_dir("ply") + "/c.ply";
  write_ply(path, sample_cloud(true));
  expect_same(read_ply(path), sample_cloud(true));
}

TEST(Ply, WritesStandardHeaderAndRgbOrder) {
  const std::string path = scratch_dir("ply") + "/c.ply";
  write_ply(path, sample_cloud(true));
  const std::string bytes = read_file(path);
  const std::string header = kHeader + "property float confidence\nend_header\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.size(), header.size() + 5 * 19);
  const std::string first_color = bytes.substr(header.size() + 12, 3);
  EXPECT_EQ(first_color, std::string("\xff\x00\x00", 3));  // BGR (0, 0, 255) is red
}

TEST(Ply, EmptyCloudRoundTrips) {
  const std::string path = scratch_dir("ply") + "/c.ply";
  write_ply(path, PointCloud{});
  EXPECT_TRUE(read_ply(path).points.empty());
}

TEST(Ply, WriteRejectsMismatchedSizesAndLeavesNothing) {
  const std::string dir = scratch_dir("ply");
  PointCloud cloud = sample_cloud(true);
  cloud.confidence.pop_back();
  EXPECT_THROW(write_ply(dir + "/c.ply", cloud), std::invalid_argument);
  cloud = sample_cloud(false);
  cloud.colors.pop_back();
  EXPECT_THROW(write_ply(dir + "/c.ply", cloud), std::invalid_argument);
  EXPECT_TRUE(file_names(dir).empty());
}

TEST(Ply, RejectsMissingAndForeignFiles) {
  const std::string dir = scratch_dir("ply");
  expect_rejected([&] { read_ply(dir + "/absent.ply"); }, dir + "/absent.ply", "cannot open");
  write_file(dir + "/obj.ply", "v 1 2 3\n");
  expect_rejected([&] { read_ply(dir + "/obj.ply"); }, dir + "/obj.ply", "not a PLY file");
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
      "end_header\n1\n";
  write_file(dir + "/ascii.ply", ascii);
  expect_rejected([&] { read_ply(dir + "/ascii.ply"); }, dir + "/ascii.ply",
                  "unsupported header line 'format ascii 1.0'");
  write_file(dir + "/props.ply",
             "ply\nformat binary_little_endian 1.0\nelement vertex 0\n"
             "property float x\nend_header\n");
  expect_rejected([&] { read_ply(dir + "/props.ply"); }, dir + "/props.ply",
                  "x y z red green blue");
}

TEST(Ply, RejectsBadCountsTruncationAndTrailingBytes) {
  const std::string dir = scratch_dir("ply");
  write_ply(dir + "/c.ply", sample_cloud(false));
  const std::string bytes = read_file(dir + "/c.ply");
  write_file(dir + "/short.ply", bytes.substr(0, bytes.size() - 1));
  expect_rejected([&] { read_ply(dir + "/short.ply"); }, dir + "/short.ply", "(truncated)");
  write_file(dir + "/long.ply", bytes + "x");
  expect_rejected([&] { read_ply(dir + "/long.ply"); }, dir + "/long.ply", "(trailing bytes)");
  std::string huge = bytes;
  huge.replace(huge.find("vertex 5"), 8, "vertex 99999999999");
  write_file(dir + "/huge.ply", huge);
  expect_rejected([&] { read_ply(dir + "/huge.ply"); }, dir + "/huge.ply",
                  "vertex count must be an integer in 0..1e9");
  std::string negative = bytes;
  negative.replace(negative.find("vertex 5"), 8, "vertex -5");
  write_file(dir + "/negative.ply", negative);
  expect_rejected([&] { read_ply(dir + "/negative.ply"); }, dir + "/negative.ply",
                  "vertex count must be");
}

}  // namespace
}  // namespace tistsl::stages
