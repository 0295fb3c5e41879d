// open_stacked_video of pair_source.h: case (c) of stereo_directory.h, one stacked video.
#include "stages/video/pair_source.h"
#include "stages/video/stack_layout.h"
#include "stages/video/video_sequence.h"

namespace tistsl::stages {

namespace {

class StackedPairs : public PairSource {
 public:
  StackedPairs(const std::string& path, StackLayout layout)
      : video_(path),
        layout_(layout),
        size_(stacked_view_size(video_.frame_size(), layout, path)) {}
  std::size_t count() const override { return video_.frame_count(); }
  cv::Size size() const override { return size_; }
  std::string name(std::size_t raw) const override { return video_frame_name(raw); }
  void read(std::size_t raw, cv::Mat& left, cv::Mat& right) override {
    split_stacked(video_.read(raw), layout_, left, right);
  }

 private:
  VideoReader video_;
  StackLayout layout_;
  cv::Size size_;
};

}  // namespace

std::unique_ptr<PairSource> open_stacked_video(const std::string& path, StackLayout layout) {
  stacked_view_size(cv::Size(2, 2), layout, path);  // reject kNone before decoding anything
  return std::make_unique<StackedPairs>(path, layout);
}

}  // namespace tistsl::stages
