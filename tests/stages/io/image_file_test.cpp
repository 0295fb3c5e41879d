#include "stages/io/image_file.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::read_file;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

TEST(ImageFile, ReadsRgbaGreyAndSixteenBitAsBgr) {
  const std::string dir = scratch_dir("image_file");
  cv::imwrite(dir + "/rgba.png", cv::Mat(2, 3, CV_8UC4, cv::Scalar(10, 20, 30, 0)));
  cv::imwrite(dir + "/grey.png", cv::Mat(2, 3, CV_8UC1, cv::Scalar(77)));
  cv::imwrite(dir + "/deep.png", cv::Mat(2, 3, CV_16UC3, cv::Scalar(257 * 4, 257 * 100, 65535)));
  const cv::Mat rgba = read_bgr_image(dir + "/rgba.png");
  ASSERT_EQ(rgba.type(), CV_8UC3);
  EXPECT_EQ(rgba.at<cv::Vec3b>(1, 2), cv::Vec3b(10, 20, 30));
  const cv::Mat grey = read_bgr_image(dir + "/grey.png");
  ASSERT_EQ(grey.type(), CV_8UC3);
  EXPECT_EQ(grey.at<cv::Vec3b>(0, 0), cv::Vec3b(77, 77, 77));
  const cv::Mat deep = read_bgr_image(dir + "/deep.png");
  ASSERT_EQ(deep.type(), CV_8UC3);
  EXPECT_EQ(deep.at<cv::Vec3b>(0, 1), cv::Vec3b(4, 100, 255));
}

TEST(ImageFile, RejectsTruncatedUnreadableAndFloatImagesNamingTheFile) {
  const std::string dir = scratch_dir("image_file");
  cv::Mat noise(64, 64, CV_8UC3);
  cv::randu(noise, 0, 255);
  for (const char* name : {"a.png", "a.jpg"}) {
    cv::imwrite(dir + "/" + name, noise);
    const std::string bytes = read_file(dir + "/" + name);
    write_file(dir + "/cut_" + name, bytes.substr(0, bytes.size() / 2));
  }
  EXPECT_EQ(read_bgr_image(dir + "/a.jpg").size(), noise.size());
  expect_rejected([&] { read_bgr_image(dir + "/cut_a.png"); }, dir + "/cut_a.png", "decode");
  expect_rejected([&] { read_bgr_image(dir + "/cut_a.jpg"); }, dir + "/cut_a.jpg", "truncated");
  write_file(dir + "/garbage.png", "not a png");
  expect_rejected([&] { read_bgr_image(dir + "/garbage.png"); }, dir + "/garbage.png", "decode");
  write_file(dir + "/empty.png", "");
  expect_rejected([&] { read_bgr_image(dir + "/empty.png"); }, dir + "/empty.png", "empty");
  expect_rejected([&] { read_bgr_image(dir + "/absent.png"); }, dir + "/absent.png", "cannot open");
  cv::imwrite(dir + "/float.tiff", cv::Mat(2, 2, CV_32FC1, cv::Scalar(1.5f)));
  expect_rejected([&] { read_bgr_image(dir + "/float.tiff"); }, dir + "/float.tiff", "float");
}

}  // namespace
}  // namespace tistsl::stages
