#include "stages/video/video_sequence.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "stages/io/image_file.h"
#include "stages/io/size_text.h"

namespace tistsl::stages {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error("video '" + path + "': " + rule);
}

}  // namespace

bool is_video_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mp4" || ext == ".avi" || ext == ".mkv" || ext == ".mov";
}

VideoReader::VideoReader(const std::string& path) : path_(path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) fail(path, "cannot open file");
  reopen();
  cv::Mat first;
  if (!capture_.read(first) || first.empty()) fail(path, "holds no decodable frame");
  size_ = first.size();
  count_ = 1;
  while (capture_.grab()) ++count_;
  next_ = count_;  // the decoder is at the end: the first read() reopens
}

void VideoReader::reopen() {
  capture_.release();
  // FFmpeg reads every container listed in is_video_file; OpenCV's own MJPEG reader is the
  // fallback for MJPG .avi files on builds without it. CAP_ANY would also try GStreamer and the
  // image-sequence reader, which print noise for files they cannot read.
  try {
    if (!capture_.open(path_, cv::CAP_FFMPEG)) capture_.open(path_, cv::CAP_OPENCV_MJPEG);
  } catch (const cv::Exception& e) {
    fail(path_, "cannot be opened: " + e.err);
  }
  if (!capture_.isOpened()) fail(path_, "cannot be opened (not a video, or no decoder for it)");
  next_ = 0;
}

cv::Mat VideoReader::read(std::size_t index) {
  if (index >= count_) {
    throw std::out_of_range("video '" + path_ + "': frame " + std::to_string(index) +
                            " is past the end (" + std::to_string(count_) + " frames)");
  }
  if (index < next_) reopen();
  for (; next_ < index; ++next_) {
    if (!capture_.grab()) fail(path_, "cannot decode frame " + std::to_string(next_));
  }
  cv::Mat frame;
  if (!capture_.read(frame) || frame.empty()) {
    next_ = count_;
    fail(path_, "cannot decode frame " + std::to_string(index));
  }
  ++next_;
  if (frame.size() != size_) {
    fail(path_, "frame " + std::to_string(index) + " is " + size_text(frame.size()) +
                    " but the first frame is " + size_text(size_));
  }
  return to_bgr8(frame, path_);
}

std::string video_frame_name(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%06zu", index);
  return name;
}

}  // namespace tistsl::stages
