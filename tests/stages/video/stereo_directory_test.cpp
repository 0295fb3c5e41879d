#include "stages/video/stereo_directory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/io/flo.h"
#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::expect_rejected;
using tistsl::testing::read_file;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
const cv::Size kSize(32, 24);

// A flat image whose blue channel tells which frame (and side) it is.
cv::Mat flat(int value, cv::Size size = kSize) {
  return cv::Mat(size, CV_8UC3, cv::Scalar(value, 50, 200));
}

// dir/left/<left_i> and dir/right/<right_i>, frame i coloured 10 * i (+ 1 on the right).
void write_folders(const std::string& dir, const std::vector<std::string>& left,
                   const std::vector<std::string>& right) {
  fs::create_directories(dir + "/left");
  fs::create_directories(dir + "/right");
  for (std::size_t i = 0; i < left.size(); ++i) {
    cv::imwrite(dir + "/left/" + left[i], flat(10 * static_cast<int>(i)));
  }
  for (std::size_t i = 0; i < right.size(); ++i) {
    cv::imwrite(dir + "/right/" + right[i], flat(10 * static_cast<int>(i) + 1));
  }
}

std::vector<std::string> numbered(const std::string& prefix, int count) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) names.push_back(prefix + std::to_string(i) + ".png");
  return names;
}

void write_video(const std::string& path, const std::vector<cv::Mat>& frames) {
  // OpenCV's own MJPEG writer keeps odd sizes (FFmpeg's rounds them to even).
  cv::VideoWriter writer(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                         10.0, frames[0].size());
  ASSERT_TRUE(writer.isOpened()) << path;
  for (const cv::Mat& frame : frames) writer.write(frame);
}

TEST(StereoDirectory, PairsImageFoldersInNaturalOrder) {
  const std::string dir = scratch_dir("stereo_directory") + "/clip";
  write_folders(dir, {"img10.png", "img2.png", "img1.png"}, {"r10.png", "r2.png", "r1.png"});
  // Sorted left: img1, img2, img10 were written as frames 2, 1, 0.
  SequencePtr sequence = open_stereo_directory(dir);
  EXPECT_EQ(sequence->name(), "clip");
  ASSERT_EQ(sequence->size(), 3u);
  EXPECT_EQ(sequence->image_size(), kSize);
  EXPECT_FALSE(sequence->geometry().has_value());
  const std::vector<std::string> names = {"img1", "img2", "img10"};
  const std::vector<int> blue = {20, 10, 0};
  for (std::size_t i = 0; i < 3; ++i) {
    const StereoFrame frame = sequence->read(i);
    EXPECT_EQ(frame.sequence, "clip");
    EXPECT_EQ(frame.index, i);
    EXPECT_EQ(frame.name, names[i]);
    EXPECT_EQ(frame.left.at<cv::Vec3b>(0, 0)[0], blue[i]);
    EXPECT_EQ(frame.right.at<cv::Vec3b>(0, 0)[0], blue[i] + 1);
    EXPECT_TRUE(frame.disparity.empty());
    EXPECT_TRUE(frame.flow.empty());
  }
  EXPECT_THROW(sequence->read(3), std::out_of_range);
}

TEST(StereoDirectory, DropsAlphaAndExpandsGrey) {
  const std::string dir = scratch_dir("stereo_directory");
  fs::create_directories(dir + "/left");
  fs::create_directories(dir + "/right");
  cv::imwrite(dir + "/left/a.png", cv::Mat(kSize, CV_8UC4, cv::Scalar(1, 2, 3, 0)));
  cv::imwrite(dir + "/right/a.png", cv::Mat(kSize, CV_8UC1, cv::Scalar(9)));
  const StereoFrame frame = open_stereo_directory(dir)->read(0);
  ASSERT_EQ(frame.left.type(), CV_8UC3);
  ASSERT_EQ(frame.right.type(), CV_8UC3);
  EXPECT_EQ(frame.left.at<cv::Vec3b>(5, 5), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(frame.right.at<cv::Vec3b>(5, 5), cv::Vec3b(9, 9, 9));
}

TEST(StereoDirectory, AppliesFrameRangeAndStride) {
  const std::string dir = scratch_dir("stereo_directory");
  write_folders(dir, numbered("l", 7), numbered("r", 7));
  StereoInputOptions options;
  options.range = {1, 6, 2};
  SequencePtr sequence = open_stereo_directory(dir, options);
  ASSERT_EQ(sequence->size(), 3u);
  EXPECT_EQ(sequence->read(0).name, "l1");
  EXPECT_EQ(sequence->read(2).name, "l5");
  EXPECT_EQ(sequence->read(2).index, 2u);
  EXPECT_EQ(sequence->read(1).left.at<cv::Vec3b>(0, 0)[0], 30);
  options.range = {5, 100, 1};  // last past the end is clamped
  EXPECT_EQ(open_stereo_directory(dir, options)->size(), 2u);
}

TEST(StereoDirectory, SelectFramesRejectsBadRanges) {
  EXPECT_EQ(select_frames({0, 0, 3}, 7, "d"), (std::vector<std::size_t>{0, 3, 6}));
  const auto message = [](FrameRange range) {
    try {
      select_frames(range, 7, "dir");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({0, 0, 0}).find("frame range of 'dir': stride must be >= 1"),
            std::string::npos);
  EXPECT_NE(message({4, 3, 1}).find("last (3) must be greater than first (4)"), std::string::npos);
  EXPECT_NE(message({7, 0, 1}).find("first frame 7 is past the end (7 frames)"), std::string::npos);
}

TEST(StereoDirectory, MatchesGroundTruthByStemAndMarksNanUnknown) {
  const std::string dir = scratch_dir("stereo_directory");
  write_folders(dir, numbered("f", 4), numbered("r", 4));
  fs::create_directories(dir + "/disparity");
  fs::create_directories(dir + "/flow");
  cv::Mat pfm(kSize, CV_32FC1, cv::Scalar(12.5f));
  pfm.at<float>(3, 4) = kNan;
  pfm.at<float>(3, 5) = std::numeric_limits<float>::infinity();
  write_pfm(dir + "/disparity/f0.pfm", pfm);
  write_png16_disparity(dir + "/disparity/f1.png", cv::Mat(kSize, CV_32FC1, cv::Scalar(3.25f)));
  cv::Mat tiff(kSize, CV_32FC1, cv::Scalar(7.0f));
  tiff.at<float>(0, 0) = kNan;
  write_float_tiff(dir + "/disparity/f2.tiff", tiff);
  cv::Mat flow(kSize, CV_32FC2, cv::Scalar(1.0f, -2.0f));
  flow.at<cv::Vec2f>(1, 1) = cv::Vec2f(kNan, 1e10f);
  write_flo(dir + "/flow/f1.flo", flow);

  SequencePtr sequence = open_stereo_directory(dir);
  const StereoFrame f0 = sequence->read(0), f1 = sequence->read(1), f2 = sequence->read(2);
  ASSERT_EQ(f0.disparity.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(f0.disparity.at<float>(0, 0), 12.5f);
  EXPECT_EQ(f0.disparity.at<float>(3, 4), 0.0f);
  EXPECT_EQ(f0.disparity.at<float>(3, 5), 0.0f);
  EXPECT_FLOAT_EQ(f1.disparity.at<float>(2, 2), 3.25f);
  EXPECT_FLOAT_EQ(f2.disparity.at<float>(1, 0), 7.0f);
  EXPECT_EQ(f2.disparity.at<float>(0, 0), 0.0f);
  EXPECT_TRUE(sequence->read(3).disparity.empty());
  EXPECT_TRUE(f0.flow.empty());
  ASSERT_EQ(f1.flow.type(), CV_32FC2);
  EXPECT_EQ(f1.flow.at<cv::Vec2f>(0, 0), cv::Vec2f(1.0f, -2.0f));
  EXPECT_EQ(f1.flow.at<cv::Vec2f>(1, 1), cv::Vec2f(0.0f, 0.0f));
}

TEST(StereoDirectory, RejectsGroundTruthOfAnotherSize) {
  const std::string dir = scratch_dir("stereo_directory");
  write_folders(dir, numbered("f", 1), numbered("r", 1));
  fs::create_directories(dir + "/disparity");
  write_pfm(dir + "/disparity/f0.pfm", cv::Mat(5, 5, CV_32FC1, cv::Scalar(1.0f)));
  SequencePtr sequence = open_stereo_directory(dir);
  expect_rejected([&] { sequence->read(0); }, dir + "/disparity/f0.pfm",
                  "is 5x5 but frames are 32x24");
}

TEST(StereoDirectory, RejectsMissingEmptyAndUnmatchedDirectories) {
  const std::string dir = scratch_dir("stereo_directory");
  expect_rejected([&] { open_stereo_directory(dir + "/absent"); }, dir + "/absent",
                  "does not exist");
  expect_rejected([&] { open_stereo_directory(dir); }, dir, "found no left/ + right/");
  fs::create_directories(dir + "/left");
  expect_rejected([&] { open_stereo_directory(dir); }, dir, "has left/ but no right/");
  fs::create_directories(dir + "/right");
  expect_rejected([&] { open_stereo_directory(dir); }, dir + "/left", "holds no images");
}

TEST(StereoDirectory, RejectsCountAndSizeMismatches) {
  const std::string root = scratch_dir("stereo_directory");
  write_folders(root + "/counts", numbered("l", 3), numbered("r", 2));
  expect_rejected([&] { open_stereo_directory(root + "/counts"); }, root + "/counts",
                  "left/ has 3 images but right/ has 2");
  write_folders(root + "/sizes", numbered("l", 2), numbered("r", 2));
  cv::imwrite(root + "/sizes/right/r0.png", flat(1, cv::Size(16, 24)));
  expect_rejected([&] { open_stereo_directory(root + "/sizes"); }, root + "/sizes/right/r0.png",
                  "is 32x24 but");
  write_folders(root + "/later", numbered("l", 3), numbered("r", 3));
  cv::imwrite(root + "/later/left/l2.png", flat(1, cv::Size(16, 24)));
  SequencePtr later = open_stereo_directory(root + "/later");
  EXPECT_NO_THROW(later->read(1));
  expect_rejected([&] { later->read(2); }, root + "/later/left/l2.png",
                  "is 16x24 but the first frame is 32x24");
}

TEST(StereoDirectory, RejectsATruncatedImageWhenReadNamingIt) {
  const std::string dir = scratch_dir("stereo_directory");
  write_folders(dir, numbered("l", 2), numbered("r", 2));
  cv::Mat noise(kSize, CV_8UC3);
  cv::randu(noise, 0, 255);
  cv::imwrite(dir + "/right/r1.png", noise);
  const std::string bytes = read_file(dir + "/right/r1.png");
  write_file(dir + "/right/r1.png", bytes.substr(0, bytes.size() - 30));
  SequencePtr sequence = open_stereo_directory(dir);
  expect_rejected([&] { sequence->read(1); }, dir + "/right/r1.png", "decode");
}

TEST(StereoDirectory, ReadsTwoVideosWithFrameNamesAndGroundTruth) {
  const std::string dir = scratch_dir("stereo_directory");
  std::vector<cv::Mat> left, right;
  for (int i = 0; i < 4; ++i) {
    left.push_back(flat(40 * i));
    right.push_back(flat(40 * i + 20));
  }
  write_video(dir + "/left.avi", left);
  write_video(dir + "/right.avi", right);
  fs::create_directories(dir + "/disparity");
  write_pfm(dir + "/disparity/frame_000003.pfm", cv::Mat(kSize, CV_32FC1, cv::Scalar(2.0f)));
  StereoInputOptions options;
  options.range = {1, 0, 2};
  SequencePtr sequence = open_stereo_directory(dir, options);
  ASSERT_EQ(sequence->size(), 2u);
  const StereoFrame second = sequence->read(1);
  EXPECT_EQ(second.name, "frame_000003");  // index in the video, before stride
  EXPECT_NEAR(second.left.at<cv::Vec3b>(8, 8)[0], 120, 4);
  EXPECT_NEAR(second.right.at<cv::Vec3b>(8, 8)[0], 140, 4);
  EXPECT_FALSE(second.disparity.empty());
  EXPECT_EQ(sequence->read(0).name, "frame_000001");
  EXPECT_TRUE(sequence->read(0).disparity.empty());

  write_video(dir + "/right.avi", {right[0], right[1]});
  expect_rejected([&] { open_stereo_directory(dir); }, dir + "/left.avi",
                  "has 4 frames but '" + dir + "/right.avi' has 2");
  fs::remove(dir + "/right.avi");
  expect_rejected([&] { open_stereo_directory(dir); }, dir, "has left.avi but no right video");
}

TEST(StereoDirectory, SplitsAStackedVideoWithTheGivenLayout) {
  const std::string dir = scratch_dir("stereo_directory");
  cv::Mat stacked(48, 32, CV_8UC3, cv::Scalar(30, 30, 30));
  stacked.rowRange(24, 48).setTo(cv::Scalar(200, 200, 200));
  write_video(dir + "/rgb.avi", {stacked, stacked, stacked});
  expect_rejected([&] { open_stereo_directory(dir); }, dir + "/rgb.avi", "pass --layout");
  StereoInputOptions options;
  options.layout = StackLayout::kTopBottom;
  SequencePtr sequence = open_stereo_directory(dir, options);
  ASSERT_EQ(sequence->size(), 3u);
  EXPECT_EQ(sequence->image_size(), cv::Size(32, 24));
  const StereoFrame frame = sequence->read(2);
  EXPECT_EQ(frame.name, "frame_000002");
  EXPECT_NEAR(frame.left.at<cv::Vec3b>(4, 4)[1], 30, 4);
  EXPECT_NEAR(frame.right.at<cv::Vec3b>(20, 4)[1], 200, 4);
  // The video itself may be named too.
  EXPECT_EQ(open_stereo_directory(dir + "/rgb.avi", options)->name(), "rgb");
  options.layout = StackLayout::kSideBySide;
  EXPECT_EQ(open_stereo_directory(dir, options)->image_size(), cv::Size(16, 48));
}

TEST(StereoDirectory, RejectsOddStackedVideosAndAmbiguousOnes) {
  const std::string root = scratch_dir("stereo_directory");
  fs::create_directories(root + "/odd");
  write_video(root + "/odd/clip.avi", {flat(1, cv::Size(33, 26)), flat(1, cv::Size(33, 26))});
  StereoInputOptions options;
  options.layout = StackLayout::kSideBySide;
  expect_rejected([&] { open_stereo_directory(root + "/odd", options); }, root + "/odd/clip.avi",
                  "side-by-side stacked frames need an even width");
  write_video(root + "/odd/clip.avi", {flat(1, cv::Size(32, 27)), flat(1, cv::Size(32, 27))});
  options.layout = StackLayout::kTopBottom;
  expect_rejected([&] { open_stereo_directory(root + "/odd", options); }, root + "/odd/clip.avi",
                  "top-bottom stacked frames need an even height");
  fs::create_directories(root + "/two");
  write_video(root + "/two/a.avi", {flat(1)});
  write_video(root + "/two/b.avi", {flat(1)});
  expect_rejected([&] { open_stereo_directory(root + "/two", options); }, root + "/two",
                  "holds 2 videos (a.avi, b.avi");
  fs::create_directories(root + "/fake");
  write_file(root + "/fake/rgb.mp4", "not a video");
  const std::string message =
      testing::runtime_error_of([&] { open_stereo_directory(root + "/fake", options); });
  EXPECT_NE(message.find("video '" + root + "/fake/rgb.mp4'"), std::string::npos) << message;
}

}  // namespace
}  // namespace tistsl::stages
