// Videos as frame sequences, decoded with OpenCV videoio (FFmpeg).
//
// Frame counts from CAP_PROP_FRAME_COUNT are estimates from the container and often wrong, so a
// VideoReader counts frames by decoding the whole video once when it opens (about the cost of
// one pass; a SCARED rgb.mp4 of a few hundred 1280x2048 frames takes seconds). Random access
// decodes forward from the current position and reopens the video to go backwards, so reading
// in increasing order is the fast path.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>

namespace tistsl::stages {

// How one video holds both views.
enum class StackLayout {
  kNone,        // not stacked (two videos or two folders)
  kTopBottom,   // left in the top half, right in the bottom half (SCARED rgb.mp4)
  kSideBySide,  // left in the left half, right in the right half
};

// True for the video extensions a stereo directory may hold (case-insensitive): mp4, avi, mkv,
// mov.
bool is_video_file(const std::string& path);

// One video file read by frame index. Not thread-safe (the decoder is stateful).
class VideoReader {
 public:
  // Opens and counts the video. Throws std::runtime_error("video 'X': ...") when it cannot be
  // opened or holds no decodable frame.
  explicit VideoReader(const std::string& path);

  const std::string& path() const { return path_; }
  std::size_t frame_count() const { return count_; }
  cv::Size frame_size() const { return size_; }

  // Frame `index` (< frame_count()) as CV_8UC3 BGR. Throws std::out_of_range past the end,
  // std::runtime_error naming the video and the frame when it cannot be decoded or has another
  // size than the first frame.
  cv::Mat read(std::size_t index);

 private:
  void reopen();

  std::string path_;
  cv::VideoCapture capture_;
  std::size_t next_ = 0;  // index of the frame the decoder returns next
  std::size_t count_ = 0;
  cv::Size size_;
};

// Size of one view of a stacked frame of `frame_size`. Throws std::runtime_error naming `path`
// for kNone, or when the stacked dimension is odd.
cv::Size stacked_view_size(cv::Size frame_size, StackLayout layout, const std::string& path);

// Splits a stacked frame into its two views (deep copies, so they outlive the frame).
void split_stacked(const cv::Mat& frame, StackLayout layout, cv::Mat& left, cv::Mat& right);

}  // namespace tistsl::stages
