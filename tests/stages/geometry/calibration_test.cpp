#include "stages/geometry/calibration.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "tests/stages/io/format_test_util.h"
#include "tests/stages/video/synthetic_rig.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::file_names;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

// SCARED's endoscope_calibration.yaml layout: M1/M2 keys, D as 1x5, T as 3x1.
const char* const kScaredStyle = R"(%YAML:1.0
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1035.0, 0., 597.5, 0., 1035.0, 520.5, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.0005, 0.003, 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1035.0, 0., 688.6, 0., 1035.0, 521.8, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.0001, 0.001, 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 1.9e-05, -0.0016, -1.9e-05, 1., 0.0001, 0.0016, -0.0001, 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -4.14, -0.02, 0.03 ]
)";

// kScaredStyle with one key's text replaced.
std::string with(const std::string& from, const std::string& to) {
  std::string text = kScaredStyle;
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(Calibration, ReadsScaredStyleKeys) {
  const std::string path = scratch_dir("calibration") + "/endoscope_calibration.yaml";
  write_file(path, kScaredStyle);
  const StereoCalibration c = read_calibration(path);
  EXPECT_EQ(c.source, path);
  EXPECT_DOUBLE_EQ(c.K1.at<double>(0, 2), 597.5);
  EXPECT_DOUBLE_EQ(c.K2.at<double>(0, 2), 688.6);
  EXPECT_EQ(c.D1.size(), cv::Size(5, 1));
  EXPECT_EQ(c.T.size(), cv::Size(1, 3));
  EXPECT_DOUBLE_EQ(c.T.at<double>(0), -4.14);
  EXPECT_TRUE(c.image_size.empty());
  EXPECT_FALSE(is_rectified(c));
}

TEST(Calibration, NormalisesColumnDistortionRowTranslationAndRotationVector) {
  const std::string dir = scratch_dir("calibration");
  std::string text = with("rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.0005",
                          "rows: 5\n   cols: 1\n   dt: d\n   data: [ -0.0005");
  text.replace(text.find("rows: 3\n   cols: 1\n   dt: d\n   data: [ -4.14"),
               std::string("rows: 3\n   cols: 1\n   dt: d\n   data: [ -4.14").size(),
               "rows: 1\n   cols: 3\n   dt: d\n   data: [ -4.14");
  const std::string r_matrix =
      text.substr(text.find("R: !!"), text.find("T: !!") - text.find("R: !!"));
  text.replace(
      text.find(r_matrix), r_matrix.size(),
      "R: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 0.0, 0.1, 0.0 ]\n");
  write_file(dir + "/c.yaml", text);
  const StereoCalibration c = read_calibration(dir + "/c.yaml");
  EXPECT_EQ(c.D1.size(), cv::Size(5, 1));
  EXPECT_EQ(c.T.size(), cv::Size(1, 3));
  ASSERT_EQ(c.R.size(), cv::Size(3, 3));
  EXPECT_NEAR(c.R.at<double>(0, 0), std::cos(0.1), 1e-12);
  EXPECT_NEAR(c.R.at<double>(0, 2), std::sin(0.1), 1e-12);
}

TEST(Calibration, WriteReadRoundTripsYamlAndXml) {
  const std::string dir = scratch_dir("calibration");
  StereoCalibration c = testing::make_rig().calibration;
  for (const std::string name : {"out.yaml", "out.xml"}) {
    write_calibration(dir + "/" + name, c);
    const StereoCalibration back = read_calibration(dir + "/" + name);
    EXPECT_EQ(cv::norm(back.K1, c.K1, cv::NORM_INF), 0.0) << name;
    EXPECT_EQ(cv::norm(back.D2, c.D2, cv::NORM_INF), 0.0) << name;
    EXPECT_EQ(cv::norm(back.R, c.R, cv::NORM_INF), 0.0) << name;
    EXPECT_EQ(cv::norm(back.T, c.T, cv::NORM_INF), 0.0) << name;
    EXPECT_EQ(back.image_size, c.image_size) << name;
  }
  EXPECT_EQ(file_names(dir), (std::vector<std::string>{"out.xml", "out.yaml"}));
}

TEST(Calibration, ReadsImageSizeFromWidthAndHeight) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  write_file(path, std::string(kScaredStyle) + "width: 1280\nheight: 1024\n");
  EXPECT_EQ(read_calibration(path).image_size, cv::Size(1280, 1024));
  write_file(path, std::string(kScaredStyle) + "image_size: [ 640, 512 ]\n");
  EXPECT_EQ(read_calibration(path).image_size, cv::Size(640, 512));
  write_file(path, std::string(kScaredStyle) + "image_size: 640\n");
  expect_rejected([&] { read_calibration(path); }, path,
                  "key 'image_size' must be [width, height]");
}

TEST(Calibration, RejectsMissingKeysNamingThem) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  write_file(path, with("M2:", "X2:"));
  expect_rejected([&] { read_calibration(path); }, path, "missing key 'M2' or 'K2'");
  write_file(path, with("T:", "X:"));
  expect_rejected([&] { read_calibration(path); }, path, "missing key 'T'");
  write_file(path, with("D1:", "X1:"));
  expect_rejected([&] { read_calibration(path); }, path, "missing key 'D1'");
}

TEST(Calibration, RejectsWrongShapesNamingKeyAndShape) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  write_file(
      path,
      with("rows: 3\n   cols: 3\n   dt: d\n   data: [ 1035.0, 0., 597.5, 0., 1035.0, 520.5, 0., "
           "0., 1. ]",
           "rows: 3\n   cols: 2\n   dt: d\n   data: [ 1035.0, 0., 597.5, 0., 1035.0, 520.5 ]"));
  expect_rejected([&] { read_calibration(path); }, path, "key 'M1' must be 3x3, got 3x2");
  write_file(path, with("rows: 3\n   cols: 1\n   dt: d\n   data: [ -4.14, -0.02, 0.03 ]",
                        "rows: 2\n   cols: 1\n   dt: d\n   data: [ -4.14, -0.02 ]"));
  expect_rejected([&] { read_calibration(path); }, path, "key 'T' must be 3x1, got 2x1");
  write_file(path, with("rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.0005, 0.003, 0., 0., 0. ]",
                        "rows: 1\n   cols: 3\n   dt: d\n   data: [ -0.0005, 0.003, 0. ]"));
  expect_rejected([&] { read_calibration(path); }, path, "key 'D1' must be 1xN with N in");
  write_file(path, with("M1: !!opencv-matrix", "M1: 3\nunused: !!opencv-matrix"));
  expect_rejected([&] { read_calibration(path); }, path, "key 'M1' is not a matrix");
}

TEST(Calibration, RejectsNonRotationsNonFiniteValuesAndBadFiles) {
  const std::string dir = scratch_dir("calibration");
  const std::string path = dir + "/c.yaml";
  write_file(path, with("data: [ 1., 1.9e-05", "data: [ 2., 1.9e-05"));
  expect_rejected([&] { read_calibration(path); }, path, "key 'R' is not a rotation matrix");
  write_file(path, with("data: [ -4.14,", "data: [ .nan,"));
  expect_rejected([&] { read_calibration(path); }, path,
                  "key 'T' holds a value that is not finite");
  write_file(path, "not: [ yaml");
  expect_rejected([&] { read_calibration(path); }, path, "cannot parse");
  expect_rejected([&] { read_calibration(dir + "/absent.yaml"); }, dir + "/absent.yaml",
                  "cannot open file");
}

// Found by tests/fuzz/fuzz_calibration: OpenCV 4.6 overflows a stack buffer reading an n-d
// matrix that declares more than 32 sizes (a segfault without sanitizers).
TEST(Calibration, RejectsAnNdMatrixBeforeOpenCvReadsIt) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  std::string sizes = "1";
  for (int i = 1; i < 200; ++i) sizes += ", 1";
  write_file(path, with("M1: !!opencv-matrix\n   rows: 3\n   cols: 3",
                        "M1: !!opencv-nd-matrix\n   sizes: [ " + sizes + " ]"));
  expect_rejected([&] { read_calibration(path); }, path, "key 'M1' is not a matrix");
}

// Found by tests/fuzz/fuzz_calibration: OpenCV allocates the declared rows x cols (here 24 GB)
// before it compares them with the data.
TEST(Calibration, RejectsAHugeDeclaredSizeBeforeAllocatingIt) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  write_file(path, with("rows: 3\n   cols: 1\n   dt: d\n   data: [ -4.14",
                        "rows: 3\n   cols: 1000000000\n   dt: d\n   data: [ -4.14"));
  expect_rejected([&] { read_calibration(path); }, path,
                  "key 'T' must declare rows and cols in 0..64");
}

// Found by tests/fuzz/fuzz_calibration (TISTSL_FUZZ_STRICT=1): OpenCV's exceptions escaped the
// reader, std::length_error from its YAML parser and cv::Exception from a key lookup in a
// document whose top level is a sequence.
TEST(Calibration, RejectsTextOnWhichOpenCvThrowsWithOneLineNamingTheFile) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  write_file(path, "%YAML:1.0\na: {b: 1, :}\n");
  expect_rejected([&] { read_calibration(path); }, path, "cannot parse");
  write_file(path, "%YAML:1.0\n- 1\n");
  expect_rejected([&] { read_calibration(path); }, path, "cannot parse");
}

// read_calibration's error for `path`, or "timed out" when it does not return within 5 s (the
// detached thread then spins until the test binary exits).
std::string error_within_five_seconds(const std::string& path) {
  auto result = std::make_shared<std::promise<std::string>>();
  std::future<std::string> error = result->get_future();
  std::thread([path, result] {
    result->set_value(tistsl::testing::runtime_error_of([&] { read_calibration(path); }));
  }).detach();
  if (error.wait_for(std::chrono::seconds(5)) != std::future_status::ready) return "timed out";
  return error.get();
}

// Found by tests/fuzz/fuzz_calibration: OpenCV 4.6's YAML parser never returns on these files.
TEST(Calibration, RejectsYamlLayoutsOnWhichOpenCvLoopsForever) {
  const std::string path = scratch_dir("calibration") + "/c.yaml";
  const std::pair<const char*, const char*> cases[] = {
      {"%YAML:1.0\n o:3\n0dv-\n", "the first key must start in column 0"},
      {"%YAML:1.0\nM1: 1\n...\n-x\n", "a YAML document end '...' is not supported"},
      {"%YAML:1.0\n--- a: 1\nabc-\n", "'---' must stand alone on its line"},
  };
  for (const auto& [text, rule] : cases) {
    write_file(path, text);
    const std::string error = error_within_five_seconds(path);
    EXPECT_NE(error.find(rule), std::string::npos) << text << " -> " << error;
    EXPECT_NE(error.find(path), std::string::npos) << error;
  }
}

TEST(Calibration, WriteRejectsAnInvalidCalibrationAndLeavesNothing) {
  const std::string dir = scratch_dir("calibration");
  StereoCalibration c = testing::make_rig().calibration;
  c.T = cv::Mat::zeros(2, 1, CV_64F);
  EXPECT_THROW(write_calibration(dir + "/c.yaml", c), std::invalid_argument);
  EXPECT_TRUE(file_names(dir).empty());
  c = testing::make_rig().calibration;
  EXPECT_THROW(write_calibration(dir + "/absent/c.yaml", c), std::runtime_error);
  EXPECT_TRUE(file_names(dir).empty());
}

TEST(Calibration, IsRectifiedOnlyForIdentityPosesWithoutDistortion) {
  StereoCalibration c;
  c.K1 = (cv::Mat_<double>(3, 3) << 500, 0, 160, 0, 500, 120, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -4.0, 0, 0);
  EXPECT_TRUE(is_rectified(c));
  StereoCalibration changed = c;
  changed.D1 = c.D1.clone();
  changed.D1.at<double>(0) = 1e-6;
  EXPECT_FALSE(is_rectified(changed));
  changed = c;
  changed.K2 = c.K2.clone();
  changed.K2.at<double>(0, 2) = 161;
  EXPECT_FALSE(is_rectified(changed));
  changed = c;
  changed.T = (cv::Mat_<double>(3, 1) << -4.0, 0.01, 0);
  EXPECT_FALSE(is_rectified(changed));
  EXPECT_FALSE(is_rectified(testing::make_rig().calibration));
  EXPECT_FALSE(is_rectified(StereoCalibration{}));
}

}  // namespace
}  // namespace tistsl::stages
