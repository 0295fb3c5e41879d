// open_image_folders of pair_source.h: case (a) of stereo_directory.h.
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "stages/io/image_file.h"
#include "stages/io/size_text.h"
#include "stages/video/image_sequence.h"
#include "stages/video/pair_source.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

class FolderPairs : public PairSource {
 public:
  explicit FolderPairs(const std::string& root)
      : left_(list_image_files((fs::path(root) / "left").string())),
        right_(list_image_files((fs::path(root) / "right").string())) {
    if (left_.size() != right_.size()) {
      throw std::runtime_error("video directory '" + root + "': left/ has " +
                               std::to_string(left_.size()) + " images but right/ has " +
                               std::to_string(right_.size()));
    }
    size_ = read_bgr_image(left_[0]).size();
    const cv::Size right_size = read_bgr_image(right_[0]).size();
    if (right_size != size_) {
      throw std::runtime_error("video directory '" + root + "': '" + left_[0] + "' is " +
                               size_text(size_) + " but '" + right_[0] + "' is " +
                               size_text(right_size));
    }
  }

  std::size_t count() const override { return left_.size(); }
  cv::Size size() const override { return size_; }
  std::string name(std::size_t raw) const override { return fs::path(left_[raw]).stem().string(); }

  void read(std::size_t raw, cv::Mat& left, cv::Mat& right) override {
    left = checked(left_[raw]);
    right = checked(right_[raw]);
  }

 private:
  cv::Mat checked(const std::string& path) const {
    cv::Mat image = read_bgr_image(path);
    if (image.size() != size_) {
      throw std::runtime_error("image '" + path + "': is " + size_text(image.size()) +
                               " but the first frame is " + size_text(size_));
    }
    return image;
  }

  std::vector<std::string> left_, right_;
  cv::Size size_;
};

}  // namespace

std::unique_ptr<PairSource> open_image_folders(const std::string& root) {
  return std::make_unique<FolderPairs>(root);
}

}  // namespace tistsl::stages
