#include "stages/video/video_sequence.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

// Frame i is a flat colour with a bright square at x = 8 * i, easy to tell apart after MJPEG.
cv::Mat numbered_frame(int i, cv::Size size) {
  cv::Mat frame(size, CV_8UC3, cv::Scalar(40, 80, 120));
  cv::rectangle(frame, cv::Rect(8 * i, 4, 8, 8), cv::Scalar(255, 255, 255), cv::FILLED);
  return frame;
}

std::string write_video(const std::string& path, int frames, cv::Size size) {
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, size);
  EXPECT_TRUE(writer.isOpened()) << path;
  for (int i = 0; i < frames; ++i) writer.write(numbered_frame(i, size));
  return path;
}

double mean_difference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

TEST(VideoReader, CountsFramesAndReadsInAnyOrder) {
  const std::string path = write_video(scratch_dir("video") + "/clip.avi", 6, cv::Size(64, 32));
  VideoReader video(path);
  EXPECT_EQ(video.frame_count(), 6u);
  EXPECT_EQ(video.frame_size(), cv::Size(64, 32));
  for (int i : {0, 1, 4, 2, 5, 0}) {
    const cv::Mat frame = video.read(static_cast<std::size_t>(i));
    ASSERT_EQ(frame.type(), CV_8UC3);
    EXPECT_LT(mean_difference(frame, numbered_frame(i, video.frame_size())), 3.0) << "frame " << i;
  }
  EXPECT_THROW(video.read(6), std::out_of_range);
}

TEST(VideoReader, RejectsFilesThatAreNotVideos) {
  const std::string dir = scratch_dir("video");
  write_file(dir + "/fake.mp4", "this is not a video");
  const std::string message =
      testing::runtime_error_of([&] { VideoReader video(dir + "/fake.mp4"); });
  EXPECT_NE(message.find("video '" + dir + "/fake.mp4'"), std::string::npos) << message;
  expect_rejected([&] { VideoReader video(dir + "/absent.mp4"); }, dir + "/absent.mp4",
                  "cannot open file");
}

TEST(VideoReader, NamesFramesByTheirIndex) {
  EXPECT_EQ(video_frame_name(0), "frame_000000");
  EXPECT_EQ(video_frame_name(42), "frame_000042");
  EXPECT_EQ(video_frame_name(1234567), "frame_1234567");
}

TEST(StackedVideo, RecognisesVideoExtensions) {
  EXPECT_TRUE(is_video_file("a/left.mp4"));
  EXPECT_TRUE(is_video_file("rgb.MOV"));
  EXPECT_TRUE(is_video_file("x.mkv"));
  EXPECT_TRUE(is_video_file("x.avi"));
  EXPECT_FALSE(is_video_file("x.png"));
  EXPECT_FALSE(is_video_file("mp4"));
}

}  // namespace
}  // namespace tistsl::stages
