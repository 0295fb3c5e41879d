// The Middlebury adapter on miniature 2003 and 2014 layouts: each file's disparity scale, inf as
// unknown, calib.txt geometry, the accepted folder depths and the errors.
#include "stages/datasets/middlebury.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "stages/io/pfm.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::random_texture;
using testing::shift_left;
using testing::write_image;
using testing::write_text;

constexpr int kShift = 5;  // true disparity of every scene, px
const cv::Size kSize(48, 24);

// A 2003 scene: left, right shifted by kShift, ground truth stored as kShift * scale.
void write_2003_scene(const std::string& dir, const std::string& left, const std::string& right,
                      const std::string& truth, int scale) {
  const cv::Mat image = random_texture(kSize, 3);
  write_image(dir + "/" + left, image);
  write_image(dir + "/" + right, shift_left(image, kShift));
  write_image(dir + "/" + truth, cv::Mat(kSize, CV_8UC1, cv::Scalar(kShift * scale)));
}

const char* const kCalib =
    "cam0=[100 0 20; 0 100 12; 0 0 1]\ncam1=[100 0 22; 0 100 12; 0 0 1]\ndoffs=2\n"
    "baseline=50.5\nwidth=48\nheight=24\nndisp=16\n";

void write_2014_scene(const std::string& dir, const std::string& calib = kCalib) {
  const cv::Mat image = random_texture(kSize, 4);
  write_image(dir + "/im0.png", image);
  write_image(dir + "/im1.png", shift_left(image, kShift));
  cv::Mat truth(kSize, CV_32FC1, cv::Scalar(static_cast<float>(kShift)));
  truth.row(0).setTo(std::numeric_limits<float>::infinity());
  write_pfm(dir + "/disp0.pfm", truth);
  write_text(dir + "/calib.txt", calib);
}

TEST(Middlebury, Reads2003ScenesWithEachFilesScale) {
  const std::string root = tistsl::testing::scratch_dir("middlebury_2003");
  write_2003_scene(root + "/cones", "im2.png", "im6.png", "disp2.png", 4);
  write_2003_scene(root + "/venus", "im2.png", "im6.png", "disp2.pgm", 8);
  write_2003_scene(root + "/tsukuba", "im3.png", "im4.png", "disp3.pgm", 16);
  Dataset dataset = open_middlebury(root);
  EXPECT_EQ(dataset.kind, "middlebury");
  ASSERT_EQ(dataset.sequences.size(), 3u);
  const char* const names[] = {"cones", "tsukuba", "venus"};
  for (std::size_t s = 0; s < 3; ++s) {
    DatasetSequence& entry = dataset.sequences[s];
    EXPECT_EQ(entry.sequence->name(), names[s]);
    EXPECT_EQ(entry.labelled, std::vector<std::size_t>{0});
    EXPECT_FALSE(entry.sequence->geometry().has_value());
    const StereoFrame frame = entry.sequence->read(0);
    EXPECT_EQ(frame.name, names[s]);
    EXPECT_FLOAT_EQ(frame.disparity.at<float>(10, 20), kShift) << names[s];
    EXPECT_GT(testing::warp_errors(frame).ratio(), 10.0) << names[s];
  }
  MiddleburyOptions options;
  options.disparity_scale = 2.0;
  Dataset overridden = open_middlebury(root, options);
  EXPECT_FLOAT_EQ(overridden.sequences[0].sequence->read(0).disparity.at<float>(10, 20), 10.0f);
}

TEST(Middlebury, Reads2014SceneWithInfAsUnknownAndCalibGeometry) {
  const std::string root = tistsl::testing::scratch_dir("middlebury_2014");
  write_2014_scene(root + "/trainingQ/Adirondack");  // MiddEval3: two levels down
  Dataset dataset = open_middlebury(root);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  StereoSequence& sequence = *dataset.sequences[0].sequence;
  EXPECT_EQ(sequence.name(), "trainingQ/Adirondack");
  const StereoFrame frame = sequence.read(0);
  EXPECT_EQ(frame.name, "Adirondack");
  EXPECT_EQ(frame.disparity.at<float>(0, 7), 0.0f);  // inf -> unknown
  EXPECT_EQ(frame.disparity.at<float>(5, 7), static_cast<float>(kShift));
  ASSERT_TRUE(sequence.geometry().has_value());
  const StereoGeometry geometry = *sequence.geometry();
  EXPECT_DOUBLE_EQ(geometry.focal_px, 100.0);
  EXPECT_DOUBLE_EQ(geometry.baseline, 50.5);
  // depth = f * B / (d + doffs) = 100 * 50.5 / (3 + 2)
  const cv::Mat point = geometry.Q * cv::Mat(cv::Vec4d(20.0, 12.0, 3.0, 1.0));
  EXPECT_NEAR(point.at<double>(2) / point.at<double>(3), 1010.0, 1e-9);
}

TEST(Middlebury, RootMayBeTheSceneItself) {
  const std::string root = tistsl::testing::scratch_dir("middlebury_scene") + "/teddy";
  write_2003_scene(root, "im2.png", "im6.png", "disp2.png", 4);
  Dataset dataset = open_middlebury(root + "/");
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "teddy");
  EXPECT_TRUE(looks_like_middlebury(root));
}

TEST(Middlebury, SceneWithoutGroundTruthIsUnlabelled) {
  const std::string root = tistsl::testing::scratch_dir("middlebury_nogt");
  const cv::Mat image = random_texture(kSize, 5);
  write_image(root + "/s/im0.png", image);
  write_image(root + "/s/im1.png", image);
  Dataset dataset = open_middlebury(root);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_TRUE(dataset.sequences[0].labelled.empty());
  EXPECT_TRUE(dataset.sequences[0].sequence->read(0).disparity.empty());
}

void expect_error(const std::string& root, const std::string& needle) {
  try {
    open_middlebury(root);
    FAIL() << "expected an error containing " << needle;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Middlebury, BadLayoutsThrowOneLineNamingTheRoot) {
  const std::string empty = tistsl::testing::scratch_dir("middlebury_empty");
  expect_error(empty, "Middlebury dataset '" + empty + "': no scene folder (expected im0.png");
  EXPECT_FALSE(looks_like_middlebury(empty));
  expect_error(empty + "/missing", "Middlebury dataset '" + empty + "/missing': not a directory");
  const std::string bad = tistsl::testing::scratch_dir("middlebury_badcalib");
  write_2014_scene(bad + "/s", "cam0=[100 0 20; 0 100]\nbaseline=50\n");
  expect_error(bad, "calib.txt' must hold cam0 = [9 numbers]");
  MiddleburyOptions options;
  options.disparity_scale = -1.0;
  EXPECT_THROW(open_middlebury(empty, options), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
