// Stereo directories with a calibration: rectification on read, geometry, bad calibrations.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "stages/geometry/calibration.h"
#include "stages/geometry/rectification.h"
#include "stages/video/stereo_directory.h"
#include "tests/stages/io/format_test_util.h"
#include "tests/stages/video/synthetic_rig.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::expect_rejected;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

// One raw frame of the synthetic rig as a left/ + right/ directory, calibration in `name`.
std::string rig_directory(const testing::SyntheticRig& rig, const std::string& name) {
  const std::string dir = scratch_dir("stereo_calibration");
  fs::create_directories(dir + "/left");
  fs::create_directories(dir + "/right");
  cv::imwrite(dir + "/left/0001.png", testing::render_view(rig, 1));
  cv::imwrite(dir + "/right/0001.png", testing::render_view(rig, 2));
  if (!name.empty()) write_calibration(dir + "/" + name, rig.calibration);
  return dir;
}

TEST(StereoDirectoryCalibration, RectifiesOnReadAndReportsTheRectifiedGeometry) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string dir = rig_directory(rig, "calibration.yaml");
  SequencePtr sequence = open_stereo_directory(dir);
  const StereoFrame frame = sequence->read(0);
  const Rectifier rectifier(rig.calibration, rig.size);
  cv::Mat left, right;
  rectifier.rectify(cv::imread(dir + "/left/0001.png"), cv::imread(dir + "/right/0001.png"), left,
                    right);
  EXPECT_EQ(cv::norm(frame.left, left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.right, right, cv::NORM_INF), 0.0);
  ASSERT_TRUE(sequence->geometry().has_value());
  EXPECT_NEAR(sequence->geometry()->baseline, rig.baseline, 1e-9);
  EXPECT_DOUBLE_EQ(sequence->geometry()->focal_px, rectifier.geometry().focal_px);
}

TEST(StereoDirectoryCalibration, FindsScaredCalibrationAndHonoursRectifyDisabled) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string dir = rig_directory(rig, "endoscope_calibration.yaml");
  EXPECT_EQ(find_calibration(dir), dir + "/endoscope_calibration.yaml");
  StereoInputOptions options;
  options.rectify_enabled = false;
  SequencePtr sequence = open_stereo_directory(dir, options);
  EXPECT_EQ(cv::norm(sequence->read(0).left, cv::imread(dir + "/left/0001.png"), cv::NORM_INF),
            0.0);
  ASSERT_TRUE(sequence->geometry().has_value());  // frames taken as rectified by this calibration
  EXPECT_NEAR(sequence->geometry()->baseline, rig.baseline, 1e-9);
}

TEST(StereoDirectoryCalibration, UsesAnExplicitCalibrationFile) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string dir = rig_directory(rig, "");
  EXPECT_EQ(find_calibration(dir), "");
  EXPECT_FALSE(open_stereo_directory(dir)->geometry().has_value());
  const std::string elsewhere = scratch_dir("stereo_calibration") + "/rig.xml";
  write_calibration(elsewhere, rig.calibration);
  StereoInputOptions options;
  options.calibration = elsewhere;
  EXPECT_TRUE(open_stereo_directory(dir, options)->geometry().has_value());
  options.calibration = dir + "/absent.yaml";
  expect_rejected([&] { open_stereo_directory(dir, options); }, dir + "/absent.yaml",
                  "cannot open file");
}

TEST(StereoDirectoryCalibration, LeavesFramesOfARectifiedCalibrationAlone) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string dir = rig_directory(rig, "");
  const Rectifier rectifier(rig.calibration, rig.size);
  write_calibration(dir + "/calibration.yaml", rectifier.rectified_calibration());
  SequencePtr sequence = open_stereo_directory(dir);
  EXPECT_EQ(cv::norm(sequence->read(0).left, cv::imread(dir + "/left/0001.png"), cv::NORM_INF),
            0.0);
  ASSERT_TRUE(sequence->geometry().has_value());
  EXPECT_NEAR(sequence->geometry()->focal_px, rectifier.geometry().focal_px, 1e-9);
  EXPECT_NEAR(sequence->geometry()->baseline, rig.baseline, 1e-9);
}

TEST(StereoDirectoryCalibration, RejectsABadCalibrationNamingTheKey) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string dir = rig_directory(rig, "");
  write_file(dir + "/calibration.yaml",
             "%YAML:1.0\nK1: !!opencv-matrix\n   rows: 2\n   cols: 2\n"
             "   dt: d\n   data: [ 1., 0., 0., 1. ]\n");
  expect_rejected([&] { open_stereo_directory(dir); }, dir + "/calibration.yaml",
                  "key 'K1' must be 3x3, got 2x2");
}

}  // namespace
}  // namespace tistsl::stages
