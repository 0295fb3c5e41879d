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

// The name of frame `index` of a video, "frame_%06d" (index 42 -> "frame_000042"): the frame
// name of both video pair sources, so two videos and one stacked video name frames alike.
std::string video_frame_name(std::size_t index);

}  // namespace tistsl::stages
