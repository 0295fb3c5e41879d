// open_video_pair of pair_source.h: case (b) of stereo_directory.h, two videos.
#include <stdexcept>

#include "stages/io/size_text.h"
#include "stages/video/pair_source.h"
#include "stages/video/video_sequence.h"

namespace tistsl::stages {

namespace {

class VideoPairs : public PairSource {
 public:
  VideoPairs(const std::string& left, const std::string& right) : left_(left), right_(right) {
    const std::string video = "video '" + left + "': ";
    if (left_.frame_count() != right_.frame_count()) {
      throw std::runtime_error(video + "has " + std::to_string(left_.frame_count()) +
                               " frames but '" + right + "' has " +
                               std::to_string(right_.frame_count()));
    }
    if (left_.frame_size() != right_.frame_size()) {
      throw std::runtime_error(video + "frames are " + size_text(left_.frame_size()) + " but '" +
                               right + "' has " + size_text(right_.frame_size()));
    }
  }
  std::size_t count() const override { return left_.frame_count(); }
  cv::Size size() const override { return left_.frame_size(); }
  std::string name(std::size_t raw) const override { return video_frame_name(raw); }
  void read(std::size_t raw, cv::Mat& left, cv::Mat& right) override {
    left = left_.read(raw);
    right = right_.read(raw);
  }

 private:
  VideoReader left_, right_;
};

}  // namespace

std::unique_ptr<PairSource> open_video_pair(const std::string& left, const std::string& right) {
  return std::make_unique<VideoPairs>(left, right);
}

}  // namespace tistsl::stages
