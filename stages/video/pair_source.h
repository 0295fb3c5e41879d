// Where the frames of a stereo video directory come from, before frame range, ground truth and
// rectification are applied: two image folders, two videos or one stacked video, each in its own
// file (folder_pairs.cpp, video_pairs.cpp, stacked_pairs.cpp). Internal to stages/video/
// (open_stereo_directory builds one); not thread-safe.
#pragma once

#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "stages/video/stack_layout.h"

namespace tistsl::stages {

class PairSource {
 public:
  virtual ~PairSource() = default;
  virtual std::size_t count() const = 0;  // frames in the source
  virtual cv::Size size() const = 0;      // size of one view
  // File stem of the left image, or video_frame_name (index in the video) for videos.
  virtual std::string name(std::size_t raw) const = 0;
  // Reads frame `raw` (< count()) as two CV_8UC3 BGR views of size(); throws std::runtime_error
  // naming the file and the rule when a frame cannot be decoded or has another size.
  virtual void read(std::size_t raw, cv::Mat& left, cv::Mat& right) = 0;
};

// `root/left/` + `root/right/` image folders paired in natural order. Reads the first pair to
// check that both exist and have one size. Throws std::runtime_error naming the folder or file.
std::unique_ptr<PairSource> open_image_folders(const std::string& root);

// Two videos of one frame count and size. Throws std::runtime_error naming the video.
std::unique_ptr<PairSource> open_video_pair(const std::string& left, const std::string& right);

// One video holding both views (layout kTopBottom or kSideBySide). Throws std::runtime_error
// naming the video for kNone, a video that cannot be opened or an odd stacked dimension.
std::unique_ptr<PairSource> open_stacked_video(const std::string& path, StackLayout layout);

}  // namespace tistsl::stages
