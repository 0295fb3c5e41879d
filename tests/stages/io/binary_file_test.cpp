#include "stages/io/binary_file.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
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

TEST(BinaryFile, AtomicWriteThenReadRoundTrips) {
  const std::string dir = scratch_dir("binary_file");
  const std::string bytes("a\0b\nc", 5);
  write_binary_file_atomic(dir + "/x.bin", "TEST", bytes.data(), bytes.size());
  const std::vector<char> read = read_binary_file(dir + "/x.bin", "TEST");
  EXPECT_EQ(std::string(read.begin(), read.end()), bytes);
}

TEST(BinaryFile, OverwriteLeavesNoTemporaryFiles) {
  const std::string dir = scratch_dir("binary_file");
  write_binary_file_atomic(dir + "/x.bin", "TEST", "first", 5);
  write_binary_file_atomic(dir + "/x.bin", "TEST", "2nd", 3);
  EXPECT_EQ(file_names(dir), std::vector<std::string>{"x.bin"});
  EXPECT_EQ(read_file(dir + "/x.bin"), "2nd");
}

TEST(BinaryFile, WriteIntoMissingDirectoryNamesFormatAndPath) {
  const std::string path = scratch_dir("binary_file") + "/missing/x.bin";
  expect_rejected([&] { write_binary_file_atomic(path, "TEST", "x", 1); }, path,
                  "TEST '" + path + "': cannot create temporary file");
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(BinaryFile, ReadRejectsMissingFileAndDirectory) {
  const std::string dir = scratch_dir("binary_file");
  expect_rejected([&] { read_binary_file(dir + "/absent", "TEST"); }, dir + "/absent",
                  "cannot open file");
  expect_rejected([&] { read_binary_file(dir, "TEST"); }, dir, "cannot open file");
}

TEST(BinaryFile, LittleEndianNumbersHaveFixedByteOrder) {
  std::string bytes;
  append_little_endian(bytes, static_cast<uint32_t>(0x01020304));
  append_little_endian(bytes, 1.0f);
  EXPECT_EQ(bytes, std::string("\x04\x03\x02\x01\x00\x00\x80\x3f", 8));
  EXPECT_EQ(load_little_endian<uint32_t>(bytes.data()), 0x01020304u);
  EXPECT_EQ(load_little_endian<float>(bytes.data() + 4), 1.0f);
  EXPECT_EQ(load_little_endian<int16_t>("\xfe\xff"), -2);
}

TEST(BinaryFile, DecodeRejectsEmptyAndGarbageBytes) {
  expect_rejected([] { decode_image({}, "e.png", "IMAGE"); }, "e.png", "empty file");
  const std::vector<char> garbage = {'n', 'o', 't', ' ', 'a', 'n', ' ', 'i', 'm', 'a', 'g', 'e'};
  expect_rejected([&] { decode_image(garbage, "g.png", "IMAGE"); }, "g.png", "cannot decode");
}

TEST(BinaryFile, EncodeFailureWritesNothing) {
  const std::string path = scratch_dir("binary_file") + "/x.unknown";
  const cv::Mat image(2, 2, CV_8UC1, cv::Scalar(7));
  expect_rejected([&] { encode_image_file_atomic(path, "IMAGE", ".unknown", image); }, path,
                  "cannot encode");
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace tistsl::stages
