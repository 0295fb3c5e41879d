#include "stages/video/image_sequence.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::read_file;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

TEST(NaturalOrder, ComparesDigitRunsByValue) {
  std::vector<std::string> names = {"img10.png", "img2.png", "img1.png", "img02.png",
                                    "a10b.png",  "a9b.png",  "img.png",  "img100.png"};
  std::sort(names.begin(), names.end(), natural_less);
  EXPECT_EQ(names, (std::vector<std::string>{"a9b.png", "a10b.png", "img.png", "img1.png",
                                             "img2.png", "img02.png", "img10.png", "img100.png"}));
  EXPECT_FALSE(natural_less("img2", "img2"));
  EXPECT_TRUE(natural_less("frame_000009", "frame_000010"));
  EXPECT_TRUE(natural_less("x99999999999999999999", "x100000000000000000000"));
}

TEST(ImageFolder, ListsImagesInNaturalOrderSkippingOthers) {
  const std::string dir = scratch_dir("image_folder");
  const cv::Mat pixel(1, 1, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* name : {"f10.png", "f9.JPG", "f1.tiff", ".hidden.png"}) {
    cv::imwrite(dir + "/" + name, pixel);
  }
  write_file(dir + "/notes.txt", "not an image");
  std::filesystem::create_directory(dir + "/sub.png");
  const std::vector<std::string> files = list_image_files(dir);
  EXPECT_EQ(files, (std::vector<std::string>{dir + "/f1.tiff", dir + "/f9.JPG", dir + "/f10.png"}));
}

TEST(ImageFolder, RejectsMissingAndEmptyFolders) {
  const std::string dir = scratch_dir("image_folder");
  expect_rejected([&] { list_image_files(dir + "/absent"); }, dir + "/absent", "does not exist");
  expect_rejected([&] { list_image_files(dir); }, dir, "holds no images");
  write_file(dir + "/file", "x");
  expect_rejected([&] { list_image_files(dir + "/file"); }, dir + "/file", "is not a folder");
}

TEST(ImageFolder, ReadsRgbaGreyAndSixteenBitAsBgr) {
  const std::string dir = scratch_dir("image_folder");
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

TEST(ImageFolder, RejectsTruncatedUnreadableAndFloatImagesNamingTheFile) {
  const std::string dir = scratch_dir("image_folder");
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
  write_file(dir + "/empty.png", "");
  expect_rejected([&] { read_bgr_image(dir + "/empty.png"); }, dir + "/empty.png", "empty");
  expect_rejected([&] { read_bgr_image(dir + "/absent.png"); }, dir + "/absent.png", "cannot open");
  cv::imwrite(dir + "/float.tiff", cv::Mat(2, 2, CV_32FC1, cv::Scalar(1.5f)));
  expect_rejected([&] { read_bgr_image(dir + "/float.tiff"); }, dir + "/float.tiff", "float");
}

}  // namespace
}  // namespace tistsl::stages
