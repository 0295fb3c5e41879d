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

}  // namespace
}  // namespace tistsl::stages
