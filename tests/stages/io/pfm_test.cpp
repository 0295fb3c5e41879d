#include "stages/io/pfm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

// Every value distinct, so a flipped, mirrored or channel-swapped read fails.
cv::Mat asymmetric_pattern(int rows, int cols, int channels) {
  cv::Mat image(rows, cols, CV_32FC(channels));
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      for (int c = 0; c < channels; ++c) {
        image.ptr<float>(y)[x * channels + c] = 1000.0f * y + 10.0f * x + c + 0.25f;
      }
    }
  }
  return image;
}

void expect_equal(const cv::Mat& a, const cv::Mat& b) {
  ASSERT_EQ(a.type(), b.type());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string float_bytes(float value, bool big_endian) {
  char raw[4];
  std::memcpy(raw, &value, 4);
  const uint16_t one = 1;
  const bool host_little = *reinterpret_cast<const uint8_t*>(&one) == 1;
  if (big_endian == host_little) std::reverse(raw, raw + 4);
  return std::string(raw, 4);
}

// A 2x3 single-channel file; `rows_bottom_up` lists the file's rows as stored.
std::string file_with(const std::string& header, const std::vector<float>& rows_bottom_up,
                      bool big_endian = false) {
  std::string bytes = header;
  for (float v : rows_bottom_up) bytes += float_bytes(v, big_endian);
  return bytes;
}

std::string error_of(const std::string& path) {
  try {
    read_pfm(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

void expect_rejected(const std::string& path, const std::string& rule) {
  const std::string message = error_of(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find(rule), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(Pfm, RoundTripSingleChannelKeepsRowOrder) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/one.pfm";
  const cv::Mat image = asymmetric_pattern(5, 7, 1);
  write_pfm(path, image);
  expect_equal(read_pfm(path), image);
}

TEST(Pfm, RoundTripThreeChannels) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/three.pfm";
  const cv::Mat image = asymmetric_pattern(4, 6, 3);
  write_pfm(path, image);
  expect_equal(read_pfm(path), image);
}

TEST(Pfm, WritesLittleEndianBottomRowFirst) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/layout.pfm";
  cv::Mat image = (cv::Mat_<float>(2, 2) << 1.0f, 2.0f, 3.0f, 4.0f);
  write_pfm(path, image);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string header = "Pf\n2 2\n-1\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.substr(header.size()), file_with("", {3.0f, 4.0f, 1.0f, 2.0f}));
}

TEST(Pfm, WriteOfNonContiguousRoiIsExact) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/roi.pfm";
  const cv::Mat big = asymmetric_pattern(6, 8, 1);
  const cv::Mat roi = big(cv::Rect(1, 2, 5, 3));
  write_pfm(path, roi);
  expect_equal(read_pfm(path), roi.clone());
}

TEST(Pfm, WriteLeavesNoTemporaryFiles) {
  const std::string dir = tistsl::testing::scratch_dir("pfm");
  write_pfm(dir + "/a.pfm", asymmetric_pattern(3, 3, 1));
  write_pfm(dir + "/a.pfm", asymmetric_pattern(2, 2, 1));
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
  EXPECT_EQ(names, std::vector<std::string>{"a.pfm"});
  EXPECT_EQ(read_pfm(dir + "/a.pfm").rows, 2);
}

TEST(Pfm, WriteRejectsOtherTypes) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/bad.pfm";
  EXPECT_THROW(write_pfm(path, cv::Mat(2, 2, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(write_pfm(path, cv::Mat(2, 2, CV_32FC2, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(write_pfm(path, cv::Mat()), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
}

TEST(Pfm, WriteIntoMissingDirectoryThrowsNamingThePath) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/missing/x.pfm";
  try {
    write_pfm(path, asymmetric_pattern(2, 2, 1));
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(Pfm, ReadsBigEndianFile) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/big.pfm";
  write_bytes(path, file_with("Pf\n3 2\n1.0\n", {4, 5, 6, 1, 2, 3}, /*big_endian=*/true));
  const cv::Mat expected = (cv::Mat_<float>(2, 3) << 1, 2, 3, 4, 5, 6);
  expect_equal(read_pfm(path), expected);
}

TEST(Pfm, ToleratesTrailingSpacesInHeader) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/spaces.pfm";
  write_bytes(path, file_with("Pf \n3 2 \n-1.0 \r\n", {4, 5, 6, 1, 2, 3}));
  const cv::Mat expected = (cv::Mat_<float>(2, 3) << 1, 2, 3, 4, 5, 6);
  expect_equal(read_pfm(path), expected);
}

TEST(Pfm, DataStartingWithWhitespaceByteIsNotEaten) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/ws.pfm";
  const char raw[4] = {'\n', ' ', ' ', '?'};
  write_bytes(path, std::string("Pf\n1 1\n-1\n") + std::string(raw, 4));
  EXPECT_EQ(std::memcmp(read_pfm(path).ptr<float>(0), raw, 4), 0);
}

TEST(Pfm, KeepsInfinity) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/inf.pfm";
  const float inf = std::numeric_limits<float>::infinity();
  cv::Mat image = (cv::Mat_<float>(1, 3) << 1.0f, inf, 2.0f);
  write_pfm(path, image);
  const cv::Mat read = read_pfm(path);
  EXPECT_EQ(read.at<float>(0, 0), 1.0f);
  EXPECT_TRUE(std::isinf(read.at<float>(0, 1)) && read.at<float>(0, 1) > 0);
  EXPECT_EQ(read.at<float>(0, 2), 2.0f);
}

TEST(Pfm, ParsesBytesInMemoryAsTheFileReaderDoes) {
  const std::string bytes = file_with("Pf \n3 2 \n1.0\n", {4, 5, 6, 1, 2, 3}, /*big_endian=*/true);
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/same.pfm";
  write_bytes(path, bytes);
  expect_equal(parse_pfm(bytes, "in memory"), read_pfm(path));
  try {
    parse_pfm(bytes.substr(0, bytes.size() - 1), "disparity in memory");
    ADD_FAILURE() << "truncated bytes were accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "PFM 'disparity in memory': truncated data: expected 24 bytes for 3x2, found 23");
  }
}

TEST(Pfm, RejectsMissingFile) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/absent.pfm";
  expect_rejected(path, "cannot open");
}

TEST(Pfm, RejectsBadMagic) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/magic.pfm";
  write_bytes(path, file_with("P6\n1 1\n-1\n", {1}));
  expect_rejected(path, "bad magic");
}

TEST(Pfm, RejectsTruncatedData) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/short.pfm";
  write_bytes(path, file_with("Pf\n3 2\n-1\n", {1, 2, 3, 4, 5}));
  expect_rejected(path, "truncated");
}

TEST(Pfm, RejectsTrailingBytes) {
  const std::string path = tistsl::testing::scratch_dir("pfm") + "/long.pfm";
  write_bytes(path, file_with("Pf\n1 1\n-1\n", {1, 2}));
  expect_rejected(path, "trailing bytes");
}

TEST(Pfm, RejectsNonPositiveSizes) {
  const std::string dir = tistsl::testing::scratch_dir("pfm");
  write_bytes(dir + "/zero.pfm", "Pf\n0 2\n-1\n");
  expect_rejected(dir + "/zero.pfm", "width must be in 1..");
  write_bytes(dir + "/negative.pfm", "Pf\n2 -3\n-1\n");
  expect_rejected(dir + "/negative.pfm", "height must be in 1..");
}

TEST(Pfm, RejectsAbsurdSizesWithoutAllocating) {
  const std::string dir = tistsl::testing::scratch_dir("pfm");
  write_bytes(dir + "/huge.pfm", "PF\n99999 99999\n-1\n");
  expect_rejected(dir + "/huge.pfm", "truncated");
  write_bytes(dir + "/side.pfm", "Pf\n100001 1\n-1\n");
  expect_rejected(dir + "/side.pfm", "width must be in 1..");
  write_bytes(dir + "/overflow.pfm", "Pf\n99999999999999999999999 1\n-1\n");
  expect_rejected(dir + "/overflow.pfm", "width must be in 1..");
}

TEST(Pfm, RejectsMissingOrBadHeaderFields) {
  const std::string dir = tistsl::testing::scratch_dir("pfm");
  write_bytes(dir + "/empty.pfm", "");
  expect_rejected(dir + "/empty.pfm", "bad magic");
  write_bytes(dir + "/noheight.pfm", "Pf\n4");
  expect_rejected(dir + "/noheight.pfm", "missing height");
  write_bytes(dir + "/noscale.pfm", "Pf\n4 4\n");
  expect_rejected(dir + "/noscale.pfm", "missing scale");
  write_bytes(dir + "/zeroscale.pfm", "Pf\n1 1\n0\n" + float_bytes(1, false));
  expect_rejected(dir + "/zeroscale.pfm", "scale must be");
  write_bytes(dir + "/word.pfm", "Pf\nfour 4\n-1\n");
  expect_rejected(dir + "/word.pfm", "width must be an integer");
  write_bytes(dir + "/noend.pfm", "Pf\n1 1\n-1");
  expect_rejected(dir + "/noend.pfm", "header must end");
}

TEST(Pfm, ReadsSceneFlowDisparity) {
  TISTSL_REQUIRE_SHARED(shared);
  const cv::Mat disparity =
      read_pfm(shared + "/data/sceneflow_A-0032-0006/disparity/left/A-0032-0006.pfm");
  ASSERT_EQ(disparity.type(), CV_32FC1);
  EXPECT_EQ(disparity.cols, 960);
  EXPECT_EQ(disparity.rows, 540);
  double min_value = 0.0;
  double max_value = 0.0;
  cv::minMaxLoc(disparity, &min_value, &max_value);
  EXPECT_GT(min_value, 0.0);
  EXPECT_LT(max_value, 400.0);
  EXPECT_TRUE(cv::checkRange(disparity));
}

}  // namespace
}  // namespace tistsl::stages
