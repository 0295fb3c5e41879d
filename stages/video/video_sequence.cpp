#include "stages/video/video_sequence.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "stages/video/image_sequence.h"
#include "stages/video/pair_source.h"

namespace tistsl::stages {

namespace {

std::string size_text(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

std::string frame_name(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%06zu", index);
  return name;
}

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error("video '" + path + "': " + rule);
}

class VideoPairs : public PairSource {
 public:
  VideoPairs(const std::string& left, const std::string& right) : left_(left), right_(right) {
    if (left_.frame_count() != right_.frame_count()) {
      fail(left, "has " + std::to_string(left_.frame_count()) + " frames but '" + right + "' has " +
                     std::to_string(right_.frame_count()));
    }
    if (left_.frame_size() != right_.frame_size()) {
      fail(left, "frames are " + size_text(left_.frame_size()) + " but '" + right + "' has " +
                     size_text(right_.frame_size()));
    }
  }
  std::size_t count() const override { return left_.frame_count(); }
  cv::Size size() const override { return left_.frame_size(); }
  std::string name(std::size_t raw) const override { return frame_name(raw); }
  void read(std::size_t raw, cv::Mat& left, cv::Mat& right) override {
    left = left_.read(raw);
    right = right_.read(raw);
  }

 private:
  VideoReader left_, right_;
};

class StackedPairs : public PairSource {
 public:
  StackedPairs(const std::string& path, StackLayout layout)
      : video_(path),
        layout_(layout),
        size_(stacked_view_size(video_.frame_size(), layout, path)) {}
  std::size_t count() const override { return video_.frame_count(); }
  cv::Size size() const override { return size_; }
  std::string name(std::size_t raw) const override { return frame_name(raw); }
  void read(std::size_t raw, cv::Mat& left, cv::Mat& right) override {
    split_stacked(video_.read(raw), layout_, left, right);
  }

 private:
  VideoReader video_;
  StackLayout layout_;
  cv::Size size_;
};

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

cv::Size stacked_view_size(cv::Size frame_size, StackLayout layout, const std::string& path) {
  switch (layout) {
    case StackLayout::kTopBottom:
      if (frame_size.height % 2 != 0) {
        fail(path, "top-bottom stacked frames need an even height, got " + size_text(frame_size));
      }
      return {frame_size.width, frame_size.height / 2};
    case StackLayout::kSideBySide:
      if (frame_size.width % 2 != 0) {
        fail(path, "side-by-side stacked frames need an even width, got " + size_text(frame_size));
      }
      return {frame_size.width / 2, frame_size.height};
    case StackLayout::kNone:
      break;
  }
  fail(path, "one video holds both views: pass --layout top-bottom or side-by-side");
}

void split_stacked(const cv::Mat& frame, StackLayout layout, cv::Mat& left, cv::Mat& right) {
  if (layout == StackLayout::kTopBottom) {
    const int half = frame.rows / 2;
    left = frame.rowRange(0, half).clone();
    right = frame.rowRange(half, 2 * half).clone();
  } else if (layout == StackLayout::kSideBySide) {
    const int half = frame.cols / 2;
    left = frame.colRange(0, half).clone();
    right = frame.colRange(half, 2 * half).clone();
  } else {
    throw std::invalid_argument("split_stacked: layout must be top-bottom or side-by-side");
  }
}

std::unique_ptr<PairSource> open_video_pair(const std::string& left, const std::string& right) {
  return std::make_unique<VideoPairs>(left, right);
}

std::unique_ptr<PairSource> open_stacked_video(const std::string& path, StackLayout layout) {
  stacked_view_size(cv::Size(2, 2), layout, path);  // reject kNone before decoding anything
  return std::make_unique<StackedPairs>(path, layout);
}

}  // namespace tistsl::stages
