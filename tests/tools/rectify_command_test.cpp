// `tistsl rectify` end to end: the real binary on a synthetic unrectified rig.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "stages/geometry/calibration.h"
#include "stages/geometry/rectification.h"
#include "stages/io/pfm.h"
#include "stages/video/stereo_directory.h"
#include "tests/stages/video/synthetic_rig.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

// `frames` copies of the rig's raw pair in left/ + right/, its calibration, and a ground-truth
// disparity for frame f0001.
std::string rig_input(const testing::SyntheticRig& rig, int frames) {
  const std::string dir = tistsl::testing::scratch_dir("rectify_command") + "/input";
  fs::create_directories(dir + "/left");
  fs::create_directories(dir + "/right");
  fs::create_directories(dir + "/disparity");
  const cv::Mat left = testing::render_view(rig, 1), right = testing::render_view(rig, 2);
  for (int i = 0; i < frames; ++i) {
    cv::imwrite(dir + "/left/f" + std::to_string(i) + ".png", left);
    cv::imwrite(dir + "/right/f" + std::to_string(i) + ".png", right);
  }
  stages::write_pfm(dir + "/disparity/f1.pfm", cv::Mat(rig.size, CV_32FC1, cv::Scalar(4.0f)));
  stages::write_calibration(dir + "/calibration.yaml", rig.calibration);
  return dir;
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

// The one `error: ...` line of a failed run (libraries may print their own notes around it).
std::string error_line(const CommandResult& run) {
  std::istringstream lines(run.output);
  std::string line, found;
  int count = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("error: ", 0) == 0) {
      found = line;
      ++count;
    }
  }
  return count == 1 ? found : "<" + std::to_string(count) + " error lines in: " + run.output + ">";
}

TEST(RectifyCommand, WritesARectifiedCopyWithItsCalibration) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string input = rig_input(rig, 3);
  const std::string out = fs::path(input).parent_path().string() + "/out";
  const CommandResult run = run_tistsl("rectify " + input + " --out " + out);
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("vertical disparity before: "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("vertical disparity after: "), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("warning"), std::string::npos) << run.output;
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"calibration.yaml", "disparity", "left",
                                                     "rectification.json", "right"}));
  EXPECT_EQ(names_in(out + "/left"), (std::vector<std::string>{"f0.png", "f1.png", "f2.png"}));
  EXPECT_EQ(names_in(out + "/disparity"), (std::vector<std::string>{"f1.pfm"}));

  const stages::Rectifier rectifier(rig.calibration, rig.size);
  cv::Mat left, right;
  rectifier.rectify(cv::imread(input + "/left/f2.png"), cv::imread(input + "/right/f2.png"), left,
                    right);
  EXPECT_EQ(cv::norm(cv::imread(out + "/left/f2.png"), left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(cv::imread(out + "/right/f2.png"), right, cv::NORM_INF), 0.0);

  const stages::StereoCalibration rectified = stages::read_calibration(out + "/calibration.yaml");
  EXPECT_TRUE(stages::is_rectified(rectified));
  std::ifstream json_file(out + "/rectification.json");
  const nlohmann::json json = nlohmann::json::parse(json_file);
  EXPECT_NEAR(json.at("baseline").get<double>(), rig.baseline, 1e-9);
  EXPECT_DOUBLE_EQ(json.at("focal_px").get<double>(), rectifier.geometry().focal_px);
  EXPECT_DOUBLE_EQ(json.at("P2").at(0).at(3).get<double>(), rectifier.P2().at<double>(0, 3));
  EXPECT_DOUBLE_EQ(json.at("Q").at(3).at(2).get<double>(), rectifier.Q().at<double>(3, 2));
  EXPECT_LT(json.at("vertical_disparity_after").at("mean_abs_dy_px").get<double>(), 0.5);
  EXPECT_GT(json.at("vertical_disparity_before").at("mean_abs_dy_px").get<double>(), 2.0);

  // The copy opens as an already rectified directory with the same geometry.
  stages::SequencePtr copy = stages::open_stereo_directory(out);
  ASSERT_TRUE(copy->geometry().has_value());
  EXPECT_NEAR(copy->geometry()->focal_px, rectifier.geometry().focal_px, 1e-9);
  EXPECT_NEAR(copy->geometry()->baseline, rig.baseline, 1e-9);
  EXPECT_EQ(cv::norm(copy->read(2).left, left, cv::NORM_INF), 0.0);
}

TEST(RectifyCommand, AppliesFrameRangeAndStackedLayout) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string dir = tistsl::testing::scratch_dir("rectify_command");
  const cv::Mat left = testing::render_view(rig, 1), right = testing::render_view(rig, 2);
  cv::Mat stacked;
  cv::vconcat(left, right, stacked);
  {
    cv::VideoWriter writer(dir + "/rgb.avi", cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                           stacked.size());
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 5; ++i) writer.write(stacked);
  }
  stages::write_calibration(dir + "/rig.yaml", rig.calibration);
  const CommandResult run = run_tistsl("rectify " + dir + "/rgb.avi --calibration " + dir +
                                       "/rig.yaml --layout "
                                       "top-bottom --first 1 --stride 2 --alpha 1 --out " +
                                       dir + "/out");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_EQ(names_in(dir + "/out/left"),
            (std::vector<std::string>{"frame_000001.png", "frame_000003.png"}));
  const cv::Mat first = cv::imread(dir + "/out/right/frame_000001.png");
  EXPECT_EQ(first.size(), rig.size);
}

TEST(RectifyCommand, BadInputFailsWithOneLineAndWritesNothing) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string input = rig_input(rig, 3);
  const std::string root = fs::path(input).parent_path().string();
  const std::string out = root + "/out";
  const auto expect_failure = [&](const std::string& arguments, const std::string& path,
                                  const std::string& rule) {
    const CommandResult run = run_tistsl("rectify " + arguments + " --out " + out);
    EXPECT_NE(run.status, 0) << run.output;
    const std::string line = error_line(run);
    EXPECT_NE(line.find(path), std::string::npos) << line;
    EXPECT_NE(line.find(rule), std::string::npos) << line;
    EXPECT_FALSE(fs::exists(out)) << arguments;
    EXPECT_EQ(names_in(root), (std::vector<std::string>{"input"})) << arguments;
  };
  expect_failure(input + " --calibration " + root + "/absent.yaml", root + "/absent.yaml",
                 "cannot open file");
  expect_failure(input + "/left", input + "/left", "found no left/ + right/");
  // A truncated image in the last frame is found only after two frames were written.
  const std::string last = input + "/right/f2.png";
  std::string bytes;
  {
    std::ifstream in(last, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::ofstream(last, std::ios::binary).write(bytes.data(), bytes.size() / 2);
  expect_failure(input, last, "decode");
  fs::remove(input + "/calibration.yaml");
  expect_failure(input, input, "no calibration");
}

TEST(RectifyCommand, RefusesANonEmptyOutputDirectory) {
  const testing::SyntheticRig rig = testing::make_rig();
  const std::string input = rig_input(rig, 1);
  const std::string out = fs::path(input).parent_path().string() + "/out";
  fs::create_directories(out);
  std::ofstream(out + "/keep.txt") << "user data";
  const CommandResult run = run_tistsl("rectify " + input + " --out " + out);
  EXPECT_NE(run.status, 0);
  EXPECT_NE(error_line(run).find("exists and is not empty"), std::string::npos) << run.output;
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"keep.txt"}));
}

}  // namespace
}  // namespace tistsl::tools
