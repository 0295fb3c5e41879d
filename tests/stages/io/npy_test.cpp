#include "stages/io/npy.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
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

// A version 1.0 file: magic, version, header length, then the header text padded to 64 bytes.
std::string v1_file(const std::string& dict, const std::string& data) {
  const size_t unpadded = 10 + dict.size() + 1;
  const std::string header = dict + std::string((64 - unpadded % 64) % 64, ' ') + "\n";
  std::string bytes("\x93NUMPY\x01\x00", 8);
  append_little_endian(bytes, static_cast<uint16_t>(header.size()));
  return bytes + header + data;
}

std::string floats(const std::vector<float>& values) {
  std::string bytes;
  for (float v : values) append_little_endian(bytes, v);
  return bytes;
}

cv::Mat pattern(int rows, int cols, int type) {
  cv::Mat image(rows, cols, type);
  cv::randu(image, 0, 200);
  return image;
}

TEST(Npy, MatRoundTripForEveryDtype) {
  const std::string dir = scratch_dir("npy");
  for (int type : {CV_8UC1, CV_16UC1, CV_32SC1, CV_32FC1, CV_64FC1, CV_32FC2, CV_8UC3}) {
    const cv::Mat image = pattern(3, 5, type);
    write_npy(dir + "/a.npy", image);
    const cv::Mat read = read_npy_mat(dir + "/a.npy");
    ASSERT_EQ(read.type(), type);
    EXPECT_EQ(cv::norm(read, image, cv::NORM_INF), 0.0) << cv::typeToString(type);
  }
}

TEST(Npy, MatShapesFollowChannels) {
  const std::string dir = scratch_dir("npy");
  write_npy(dir + "/gray.npy", pattern(4, 6, CV_32FC1));
  EXPECT_EQ(read_npy(dir + "/gray.npy").shape, (std::vector<int64_t>{4, 6}));
  write_npy(dir + "/flow.npy", pattern(4, 6, CV_32FC2));
  EXPECT_EQ(read_npy(dir + "/flow.npy").shape, (std::vector<int64_t>{4, 6, 2}));
}

// np.save(f, np.arange(6, dtype='<f4').reshape(2, 3)) with NumPy >= 1.23: the dict, 20 spaces of
// growth room (21 digits minus len('2')), 38 spaces of padding to 128 bytes, then '\n'.
TEST(Npy, WritesTheBytesNumpySaveWrites) {
  const std::string path = scratch_dir("npy") + "/a.npy";
  const std::string expected = std::string("\x93NUMPY\x01\x00\x76\x00", 10) +
                               "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }" +
                               std::string(20 + 38, ' ') + "\n" + floats({0, 1, 2, 3, 4, 5});
  const cv::Mat image = (cv::Mat_<float>(2, 3) << 0, 1, 2, 3, 4, 5);
  write_npy(path, image);
  EXPECT_EQ(read_file(path), expected);
  const NpyArray array = read_npy(path);
  EXPECT_EQ(array.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(array.depth, CV_32F);
}

TEST(Npy, HeadersAreAlignedAndNewlineTerminated) {
  const std::string dir = scratch_dir("npy");
  const std::vector<std::vector<int64_t>> shapes = {{}, {7}, {0, 3}, {2, 1, 3}, {1, 1, 1, 1, 1}};
  for (const auto& shape : shapes) {
    NpyArray array;
    array.shape = shape;
    array.depth = CV_16U;
    array.data.resize(array.element_count() * 2, '\x01');
    write_npy(dir + "/a.npy", array);
    const std::string bytes = read_file(dir + "/a.npy");
    const size_t data_offset = bytes.size() - array.data.size();
    EXPECT_EQ(data_offset % 64, 0u);
    EXPECT_EQ(bytes[data_offset - 1], '\n');
    const NpyArray read = read_npy(dir + "/a.npy");
    EXPECT_EQ(read.shape, shape);
    EXPECT_EQ(read.data, array.data);
  }
}

TEST(Npy, ZeroAndOneDimensionalArrays) {
  const std::string dir = scratch_dir("npy");
  write_file(dir + "/scalar.npy",
             v1_file("{'descr': '<f8', 'fortran_order': False, 'shape': (), }", [] {
               std::string bytes;
               append_little_endian(bytes, 2.5);
               return bytes;
             }()));
  const NpyArray scalar = read_npy(dir + "/scalar.npy");
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.element_count(), 1);
  EXPECT_THROW(npy_to_mat(scalar), std::invalid_argument);
  write_file(dir + "/line.npy", v1_file("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }",
                                        floats({1, 2, 3})));
  const cv::Mat line = read_npy_mat(dir + "/line.npy");
  EXPECT_EQ(line.size(), cv::Size(3, 1));
  EXPECT_EQ(line.at<float>(0, 2), 3.0f);
}

TEST(Npy, ThreeAxesBecomeChannels) {
  const std::string path = scratch_dir("npy") + "/a.npy";
  std::vector<float> values(2 * 3 * 4);
  for (size_t i = 0; i < values.size(); ++i) values[i] = static_cast<float>(i);
  write_file(path, v1_file("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }",
                           floats(values)));
  const cv::Mat image = read_npy_mat(path);
  ASSERT_EQ(image.type(), CV_32FC4);
  EXPECT_EQ(image.at<cv::Vec4f>(1, 2), cv::Vec4f(20, 21, 22, 23));
}

TEST(Npy, ReadsOtherHeaderStyles) {
  const std::string dir = scratch_dir("npy");
  // Key order, double quotes, no trailing comma and Python 2 long integers are all legal.
  write_file(
      dir + "/a.npy",
      v1_file("{\"shape\": (1L, 2L), 'descr': '<f4', 'fortran_order': False}", floats({7, 8})));
  EXPECT_EQ(read_npy_mat(dir + "/a.npy").at<float>(0, 1), 8.0f);
  const std::string header = "{'descr': '|u1', 'fortran_order': False, 'shape': (2,), }\n";
  std::string v2("\x93NUMPY\x02\x00", 8);
  append_little_endian(v2, static_cast<uint32_t>(header.size()));
  write_file(dir + "/v2.npy", v2 + header + "\x05\x06");
  const NpyArray array = read_npy(dir + "/v2.npy");
  EXPECT_EQ(array.depth, CV_8U);
  EXPECT_EQ(array.data, (std::vector<char>{5, 6}));
}

TEST(Npy, ParsesBytesInMemoryAsTheFileReaderDoes) {
  const std::string bytes =
      v1_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 3), }", floats({1, 2, 3}));
  const std::string path = scratch_dir("npy") + "/same.npy";
  write_file(path, bytes);
  const NpyArray from_bytes = parse_npy(bytes, "in memory");
  const NpyArray from_file = read_npy(path);
  EXPECT_EQ(from_bytes.shape, from_file.shape);
  EXPECT_EQ(from_bytes.depth, from_file.depth);
  EXPECT_EQ(from_bytes.data, from_file.data);
  expect_rejected([&] { parse_npy(bytes.substr(0, 20), "array in memory"); },
                  "NPY 'array in memory'", "truncated header");
}

TEST(Npy, WriteLeavesNoTemporaryFiles) {
  const std::string dir = scratch_dir("npy");
  write_npy(dir + "/a.npy", pattern(2, 2, CV_32FC1));
  write_npy(dir + "/a.npy", pattern(3, 3, CV_32FC1));
  EXPECT_EQ(file_names(dir), std::vector<std::string>{"a.npy"});
}

TEST(Npy, WriteRejectsBadArrays) {
  const std::string path = scratch_dir("npy") + "/a.npy";
  NpyArray array;
  array.shape = {2, 2};
  array.data.resize(12);
  EXPECT_THROW(write_npy(path, array), std::invalid_argument);  // 16 bytes needed
  array.data.resize(16);
  array.depth = CV_8S;
  EXPECT_THROW(write_npy(path, array), std::invalid_argument);
  array.depth = CV_32F;
  array.shape = {-2, -2};
  EXPECT_THROW(write_npy(path, array), std::invalid_argument);
  EXPECT_THROW(write_npy(path, cv::Mat()), std::invalid_argument);
  EXPECT_THROW(write_npy(path, cv::Mat(2, 2, CV_16SC1)), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Npy, RejectsBadMagicVersionAndHeaderLength) {
  const std::string dir = scratch_dir("npy");
  const std::string good =
      v1_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", floats({1}));
  write_file(dir + "/magic.npy", "\x93NUMPX" + good.substr(6));
  expect_rejected([&] { read_npy(dir + "/magic.npy"); }, dir + "/magic.npy", "bad magic");
  write_file(dir + "/version.npy", good.substr(0, 6) + "\x04" + good.substr(7));
  expect_rejected([&] { read_npy(dir + "/version.npy"); }, dir + "/version.npy",
                  "unsupported format version 4.0");
  write_file(dir + "/length.npy", good.substr(0, 8) + "\xff\xff" + good.substr(10, 20));
  expect_rejected([&] { read_npy(dir + "/length.npy"); }, dir + "/length.npy", "truncated header");
  write_file(dir + "/tiny.npy", good.substr(0, 9));
  expect_rejected([&] { read_npy(dir + "/tiny.npy"); }, dir + "/tiny.npy", "truncated header");
}

TEST(Npy, RejectsFortranOrderAndBigEndian) {
  const std::string dir = scratch_dir("npy");
  write_file(dir + "/f.npy",
             v1_file("{'descr': '<f4', 'fortran_order': True, 'shape': (1, 2), }", floats({1, 2})));
  expect_rejected([&] { read_npy(dir + "/f.npy"); }, dir + "/f.npy", "fortran_order True");
  write_file(dir + "/be.npy",
             v1_file("{'descr': '>f4', 'fortran_order': False, 'shape': (1,), }", floats({1})));
  expect_rejected([&] { read_npy(dir + "/be.npy"); }, dir + "/be.npy",
                  "big-endian dtype '>f4' is not supported");
  write_file(dir + "/c.npy",
             v1_file("{'descr': '<c8', 'fortran_order': False, 'shape': (1,), }", floats({1, 2})));
  expect_rejected([&] { read_npy(dir + "/c.npy"); }, dir + "/c.npy", "unsupported dtype '<c8'");
}

TEST(Npy, RejectsMalformedHeaders) {
  const std::string dir = scratch_dir("npy");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{'descr': '<f4', 'shape': (1,), }", "must hold the keys"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'extra': 1}", "unexpected key"},
      {"{'descr': '<f4', 'descr': '<f4', 'shape': (1,), }", "duplicate key"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1,)", "expected '}'"},
      {"{'descr': '<f4', 'fortran_order': Maybe, 'shape': (1,), }", "True or False"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (-1,), }", "non-negative integers"},
      {"{'descr: '<f4', 'fortran_order': False, 'shape': (1,), }", "expected ':'"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1,), } x", "unexpected text"},
      {"[1, 2]", "expected '{'"},
  };
  for (const auto& [dict, rule] : cases) {
    write_file(dir + "/h.npy", v1_file(dict, floats({1})));
    expect_rejected([&] { read_npy(dir + "/h.npy"); }, dir + "/h.npy", rule);
  }
}

TEST(Npy, RejectsTruncatedDataTrailingBytesAndHugeShapes) {
  const std::string dir = scratch_dir("npy");
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }";
  write_file(dir + "/short.npy", v1_file(dict, floats({1, 2, 3})));
  expect_rejected([&] { read_npy(dir + "/short.npy"); }, dir + "/short.npy",
                  "expected 16 data bytes for shape (2, 2) <f4, found 12 (truncated)");
  write_file(dir + "/long.npy", v1_file(dict, floats({1, 2, 3, 4, 5})));
  expect_rejected([&] { read_npy(dir + "/long.npy"); }, dir + "/long.npy", "(trailing bytes)");
  write_file(dir + "/huge.npy",
             v1_file("{'descr': '<f8', 'fortran_order': False, 'shape': (999999999999, "
                     "999999999999), }",
                     floats({1})));
  expect_rejected([&] { read_npy(dir + "/huge.npy"); }, dir + "/huge.npy", "too large");
}

TEST(Npy, ArraysWithoutMatrixFormAreRejectedNamingTheFile) {
  const std::string path = scratch_dir("npy") + "/4d.npy";
  write_file(path, v1_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 1, 2), }",
                           floats({1, 2})));
  EXPECT_EQ(read_npy(path).shape.size(), 4u);
  expect_rejected([&] { read_npy_mat(path); }, path, "1 to 3 axes");
}

}  // namespace
}  // namespace tistsl::stages
