// The KITTI adapter on miniature 2015 and 2012 layouts: scenes as sequences, only _10 labelled,
// PNG16 / 256, the non-occluded option and the errors.
#include "stages/datasets/kitti.h"

#include <gtest/gtest.h>

#include <string>

#include "stages/io/png16.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::random_texture;
using testing::shift_left;
using testing::write_image;

const cv::Size kSize(40, 16);

void write_frame(const std::string& root, const std::string& left, const std::string& right,
                 const std::string& stem, int shift) {
  const cv::Mat image = random_texture(kSize, std::hash<std::string>()(stem));
  write_image(root + "/" + left + "/" + stem + ".png", image);
  write_image(root + "/" + right + "/" + stem + ".png", shift_left(image, shift));
}

void write_truth(const std::string& path, float disparity) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  write_png16_disparity(path, cv::Mat(kSize, CV_32FC1, cv::Scalar(disparity)));
}

TEST(Kitti, Reads2015ScenesWithOnlyFrame10Labelled) {
  const std::string root = tistsl::testing::scratch_dir("kitti_2015");
  write_frame(root, "image_2", "image_3", "000001_10", 4);
  write_frame(root, "image_2", "image_3", "000001_11", 4);
  write_frame(root, "image_2", "image_3", "000002_10", 3);
  write_truth(root + "/disp_occ_0/000001_10.png", 4.0f);
  write_truth(root + "/disp_occ_0/000001_11.png", 4.0f);  // not a _10 frame: ignored
  write_truth(root + "/disp_noc_0/000001_10.png", 2.5f);
  EXPECT_TRUE(looks_like_kitti(root));
  Dataset dataset = open_kitti(root);
  EXPECT_EQ(dataset.kind, "kitti");
  ASSERT_EQ(dataset.sequences.size(), 2u);
  StereoSequence& first = *dataset.sequences[0].sequence;
  EXPECT_EQ(first.name(), "000001");
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(dataset.sequences[0].labelled, std::vector<std::size_t>{0});
  const StereoFrame frame = first.read(0);
  EXPECT_EQ(frame.name, "000001_10");
  EXPECT_FLOAT_EQ(frame.disparity.at<float>(5, 5), 4.0f);
  EXPECT_GT(testing::warp_errors(frame).ratio(), 10.0);
  EXPECT_EQ(first.read(1).name, "000001_11");
  EXPECT_TRUE(first.read(1).disparity.empty());
  EXPECT_EQ(dataset.sequences[1].sequence->name(), "000002");
  EXPECT_TRUE(dataset.sequences[1].labelled.empty());
  EXPECT_FALSE(first.geometry().has_value());

  KittiOptions options;
  options.non_occluded = true;
  Dataset noc = open_kitti(root, options);
  EXPECT_FLOAT_EQ(noc.sequences[0].sequence->read(0).disparity.at<float>(5, 5), 2.5f);
}

TEST(Kitti, Reads2012Layout) {
  const std::string root = tistsl::testing::scratch_dir("kitti_2012");
  write_frame(root, "colored_0", "colored_1", "000007_10", 6);
  write_truth(root + "/disp_occ/000007_10.png", 6.0f);
  Dataset dataset = open_kitti(root);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].labelled, std::vector<std::size_t>{0});
  EXPECT_FLOAT_EQ(dataset.sequences[0].sequence->read(0).disparity.at<float>(1, 1), 6.0f);
}

void expect_error(const std::string& root, const std::string& needle) {
  try {
    open_kitti(root);
    FAIL() << "expected an error containing " << needle;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Kitti, BadLayoutsThrowOneLineNamingTheRoot) {
  const std::string empty = tistsl::testing::scratch_dir("kitti_empty");
  expect_error(empty, "KITTI dataset '" + empty + "': expected image_2/ + image_3/");
  EXPECT_FALSE(looks_like_kitti(empty));
  const std::string unpaired = tistsl::testing::scratch_dir("kitti_unpaired");
  write_frame(unpaired, "image_2", "image_3", "000001_10", 1);
  write_image(unpaired + "/image_2/000003_10.png", random_texture(kSize, 1));
  expect_error(unpaired, "left frame '" + unpaired + "/image_2/000003_10.png' has no right frame");
  const std::string nothing = tistsl::testing::scratch_dir("kitti_nothing");
  std::filesystem::create_directories(nothing + "/image_2");
  std::filesystem::create_directories(nothing + "/image_3");
  expect_error(nothing, "image_2/ holds no NNNNNN_MM.png frames");
}

}  // namespace
}  // namespace tistsl::stages
