// Dataset kind detection from the folder layout, dispatch by kind, and the errors.
#include "stages/datasets/open_dataset.h"

#include <gtest/gtest.h>

#include <string>

#include "stages/io/png16.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::write_text;

// Detection only looks at names, so empty marker files are enough.
void touch(const std::string& path) { write_text(path, ""); }

TEST(OpenDataset, DetectsEachKindFromItsLayout) {
  const std::string base = tistsl::testing::scratch_dir("open_dataset_detect");
  touch(base + "/scared/dataset_1/keyframe_1/endoscope_calibration.yaml");
  touch(base + "/scared/dataset_1/keyframe_1/Left_Image.png");
  std::filesystem::create_directories(base + "/hamlyn/rectified01/image01");
  std::filesystem::create_directories(base + "/hamlyn/rectified01/image02");
  std::filesystem::create_directories(base + "/kitti/image_2");
  std::filesystem::create_directories(base + "/kitti/image_3");
  std::filesystem::create_directories(base + "/kitti2012/colored_0");
  std::filesystem::create_directories(base + "/kitti2012/colored_1");
  std::filesystem::create_directories(base + "/sceneflow/frames_cleanpass");
  std::filesystem::create_directories(base + "/sceneflow_flat/RGB_cleanpass");
  touch(base + "/middlebury/cones/im2.png");
  touch(base + "/middlebury/cones/im6.png");
  EXPECT_EQ(detect_dataset_kind(base + "/scared"), "scared");
  EXPECT_EQ(detect_dataset_kind(base + "/scared/dataset_1"), "scared");
  EXPECT_EQ(detect_dataset_kind(base + "/hamlyn"), "hamlyn");
  EXPECT_EQ(detect_dataset_kind(base + "/hamlyn/rectified01"), "hamlyn");
  EXPECT_EQ(detect_dataset_kind(base + "/kitti"), "kitti");
  EXPECT_EQ(detect_dataset_kind(base + "/kitti2012"), "kitti");
  EXPECT_EQ(detect_dataset_kind(base + "/sceneflow"), "sceneflow");
  EXPECT_EQ(detect_dataset_kind(base + "/sceneflow_flat"), "sceneflow");
  EXPECT_EQ(detect_dataset_kind(base + "/middlebury"), "middlebury");
  EXPECT_EQ(detect_dataset_kind(base + "/middlebury/cones"), "middlebury");
}

TEST(OpenDataset, AutoOpensWithTheDetectedAdapter) {
  const std::string root = tistsl::testing::scratch_dir("open_dataset_auto");
  const cv::Mat image = testing::random_texture({20, 10}, 1);
  testing::write_image(root + "/image_2/000003_10.png", image);
  testing::write_image(root + "/image_3/000003_10.png", image);
  std::filesystem::create_directories(root + "/disp_occ_0");
  write_png16_disparity(root + "/disp_occ_0/000003_10.png",
                        cv::Mat(10, 20, CV_32FC1, cv::Scalar(2.0f)));
  Dataset dataset = open_dataset(root);
  EXPECT_EQ(dataset.kind, "kitti");
  EXPECT_EQ(labelled_frames(dataset).size(), 1u);
  EXPECT_EQ(open_dataset(root, "kitti").kind, "kitti");
  EXPECT_THROW(open_dataset(root, "middlebury"), std::runtime_error);
  EXPECT_EQ(dataset_kinds().size(), 5u);
}

TEST(OpenDataset, UnknownLayoutOrKindThrowsOneLine) {
  const std::string empty = tistsl::testing::scratch_dir("open_dataset_empty");
  try {
    open_dataset(empty);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("dataset '" + empty + "': no known layout; expected a SCARED"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("Middlebury"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos);
  }
  EXPECT_THROW(detect_dataset_kind(empty + "/missing"), std::runtime_error);
  try {
    open_dataset(empty, "eth3d");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("one of auto, scared, hamlyn, kitti, sceneflow, middlebury"),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tistsl::stages
