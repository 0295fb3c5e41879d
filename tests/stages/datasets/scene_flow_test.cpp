// The Scene Flow adapter on miniature tree and flat layouts: sequences per left/ + right/ folder,
// PFM ground truth, the final-pass option and the errors.
#include "stages/datasets/scene_flow.h"

#include <gtest/gtest.h>

#include <string>

#include "stages/io/pfm.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::random_texture;
using testing::shift_left;
using testing::write_image;

const cv::Size kSize(32, 12);

void write_frame(const std::string& dir, const std::string& truth_dir, const std::string& stem,
                 int shift, bool with_truth = true) {
  const cv::Mat image = random_texture(kSize, std::hash<std::string>()(dir + stem));
  write_image(dir + "/left/" + stem + ".png", image);
  write_image(dir + "/right/" + stem + ".png", shift_left(image, shift));
  if (!with_truth) return;
  std::filesystem::create_directories(truth_dir + "/left");
  write_pfm(truth_dir + "/left/" + stem + ".pfm",
            cv::Mat(kSize, CV_32FC1, cv::Scalar(static_cast<float>(shift))));
}

TEST(SceneFlow, ReadsTheReleasedTreeAsSequences) {
  const std::string root = tistsl::testing::scratch_dir("sceneflow_tree");
  const std::string clean = root + "/frames_cleanpass/TRAIN/A/0000";
  const std::string truth = root + "/disparity/TRAIN/A/0000";
  write_frame(clean, truth, "0006", 3);
  write_frame(clean, truth, "0007", 4);
  write_frame(clean, truth, "0008", 5, /*with_truth=*/false);
  write_frame(root + "/frames_cleanpass/TRAIN/B/0001", root + "/disparity/TRAIN/B/0001", "0010", 2);
  write_frame(root + "/frames_finalpass/TRAIN/A/0000", truth, "0006", 7);
  EXPECT_TRUE(looks_like_scene_flow(root));
  Dataset dataset = open_scene_flow(root);
  EXPECT_EQ(dataset.kind, "sceneflow");
  ASSERT_EQ(dataset.sequences.size(), 2u);
  StereoSequence& a = *dataset.sequences[0].sequence;
  EXPECT_EQ(a.name(), "TRAIN/A/0000");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(dataset.sequences[0].labelled, (std::vector<std::size_t>{0, 1}));
  const StereoFrame frame = a.read(1);
  EXPECT_EQ(frame.name, "0007");
  EXPECT_FLOAT_EQ(frame.disparity.at<float>(3, 20), 4.0f);
  EXPECT_GT(testing::warp_errors(frame).ratio(), 10.0);
  EXPECT_EQ(dataset.sequences[1].sequence->name(), "TRAIN/B/0001");
  EXPECT_EQ(clips(dataset, 2, 1).size(), 2u);

  SceneFlowOptions options;
  options.final_pass = true;
  Dataset final_pass = open_scene_flow(root, options);
  ASSERT_EQ(final_pass.sequences.size(), 1u);
  EXPECT_EQ(final_pass.sequences[0].sequence->size(), 1u);
}

TEST(SceneFlow, FlatFolderFramesAreSeparateSequences) {
  const std::string root = tistsl::testing::scratch_dir("sceneflow_flat");
  write_frame(root + "/RGB_cleanpass", root + "/disparity", "A-0032-0006", 3);
  write_frame(root + "/RGB_cleanpass", root + "/disparity", "B-0001-0010", 6);
  Dataset dataset = open_scene_flow(root);
  ASSERT_EQ(dataset.sequences.size(), 2u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "A-0032-0006");
  EXPECT_EQ(dataset.sequences[1].sequence->size(), 1u);
  EXPECT_EQ(labelled_frames(dataset).size(), 2u);
  EXPECT_TRUE(clips(dataset, 2, 1).empty());
  EXPECT_FLOAT_EQ(dataset.sequences[1].sequence->read(0).disparity.at<float>(0, 0), 6.0f);
}

void expect_error(const std::string& root, const std::string& needle) {
  try {
    open_scene_flow(root);
    FAIL() << "expected an error containing " << needle;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(SceneFlow, BadLayoutsThrowOneLineNamingTheRoot) {
  const std::string empty = tistsl::testing::scratch_dir("sceneflow_empty");
  expect_error(empty,
               "Scene Flow dataset '" + empty + "': expected frames_cleanpass/ or RGB_cleanpass/");
  EXPECT_FALSE(looks_like_scene_flow(empty));
  std::filesystem::create_directories(empty + "/frames_cleanpass/TRAIN");
  expect_error(empty, "no left/ + right/ images under frames_cleanpass/");
  const std::string unpaired = tistsl::testing::scratch_dir("sceneflow_unpaired");
  write_image(unpaired + "/RGB_cleanpass/left/x.png", random_texture(kSize, 1));
  std::filesystem::create_directories(unpaired + "/RGB_cleanpass/right");
  expect_error(unpaired, "left image '" + unpaired + "/RGB_cleanpass/left/x.png' has no right");
}

}  // namespace
}  // namespace tistsl::stages
