// A real stereo video (../shared/data/real_video_1280x720) written as one top-bottom stacked mp4
// and opened as a stereo directory: the views must come back within codec tolerance.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "stages/io/image_file.h"
#include "stages/video/image_sequence.h"
#include "stages/video/stereo_directory.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

cv::Mat downscaled(const std::string& path) {
  cv::Mat small;
  cv::resize(read_bgr_image(path), small, cv::Size(320, 180), 0, 0, cv::INTER_AREA);
  return small;
}

double mean_difference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

TEST(RealVideo, TopBottomMp4OpensAsAStereoSequence) {
  TISTSL_REQUIRE_SHARED(shared);
  const std::string data = shared + "/data/real_video_1280x720";
  if (!std::filesystem::is_directory(data)) GTEST_SKIP() << data << " is absent";
  const std::vector<std::string> left = list_image_files(data + "/left");
  const std::vector<std::string> right = list_image_files(data + "/right");
  ASSERT_EQ(left.size(), right.size());
  const std::size_t frames = std::min<std::size_t>(left.size(), 6);

  const std::string dir = testing::scratch_dir("real_video");
  cv::VideoWriter writer(dir + "/rgb.mp4", cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 25.0,
                         cv::Size(320, 360));
  ASSERT_TRUE(writer.isOpened()) << "no mp4v encoder in this OpenCV";
  writer.set(cv::VIDEOWRITER_PROP_QUALITY, 100);
  std::vector<cv::Mat> expected_left, expected_right;
  for (std::size_t i = 0; i < frames; ++i) {
    expected_left.push_back(downscaled(left[i]));
    expected_right.push_back(downscaled(right[i]));
    cv::Mat stacked;
    cv::vconcat(expected_left.back(), expected_right.back(), stacked);
    writer.write(stacked);
  }
  writer.release();

  StereoInputOptions options;
  options.layout = StackLayout::kTopBottom;
  SequencePtr sequence = open_stereo_directory(dir, options);
  ASSERT_EQ(sequence->size(), frames);
  EXPECT_EQ(sequence->image_size(), cv::Size(320, 180));
  for (std::size_t i : {std::size_t{0}, frames - 1, std::size_t{1}}) {
    const StereoFrame frame = sequence->read(i);
    EXPECT_LT(mean_difference(frame.left, expected_left[i]), 6.0) << "frame " << i;
    EXPECT_LT(mean_difference(frame.right, expected_right[i]), 6.0) << "frame " << i;
    // The views are not swapped: each is much closer to its own original than to the other.
    EXPECT_LT(mean_difference(frame.left, expected_left[i]) * 2.0,
              mean_difference(frame.left, expected_right[i]) + 1.0);
  }
}

}  // namespace
}  // namespace tistsl::stages
