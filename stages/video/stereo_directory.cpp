#include "stages/video/stereo_directory.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>

#include "stages/io/size_text.h"
#include "stages/video/ground_truth.h"
#include "stages/video/image_sequence.h"
#include "stages/video/pair_source.h"
#include "stages/video/video_sequence.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& directory, const std::string& rule) {
  throw std::runtime_error("video directory '" + directory + "': " + rule);
}

std::vector<fs::path> videos_in(const fs::path& directory) {
  std::vector<fs::path> videos;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(directory, error)) {
    const std::string name = entry.path().filename().string();
    if (!name.empty() && name[0] != '.' && entry.is_regular_file(error) && is_video_file(name)) {
      videos.push_back(entry.path());
    }
  }
  std::sort(videos.begin(), videos.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.string(), b.string());
  });
  return videos;
}

const fs::path* video_with_stem(const std::vector<fs::path>& videos, const std::string& stem) {
  for (const fs::path& video : videos) {
    if (video.stem() == stem) return &video;
  }
  return nullptr;
}

std::unique_ptr<PairSource> detect_videos(const fs::path& directory, StackLayout layout) {
  const std::string dir = directory.string();
  const std::vector<fs::path> videos = videos_in(directory);
  const fs::path* left = video_with_stem(videos, "left");
  const fs::path* right = video_with_stem(videos, "right");
  if (left && right) return open_video_pair(left->string(), right->string());
  if (left || right) {
    fail(dir, "has " + (left ? *left : *right).filename().string() + " but no " +
                  (left ? "right" : "left") + " video (.mp4, .avi, .mkv or .mov)");
  }
  if (const fs::path* rgb = video_with_stem(videos, "rgb")) {
    return open_stacked_video(rgb->string(), layout);
  }
  if (videos.size() == 1) return open_stacked_video(videos[0].string(), layout);
  if (videos.size() > 1) {
    fail(dir, "holds " + std::to_string(videos.size()) + " videos (" +
                  videos[0].filename().string() + ", " + videos[1].filename().string() +
                  ", ...) and none is named left/right or rgb");
  }
  const fs::path scared = directory / "data" / "rgb.mp4";
  std::error_code error;
  if (fs::is_regular_file(scared, error)) return open_stacked_video(scared.string(), layout);
  fail(dir,
       "found no left/ + right/ image folders, no left.mp4 + right.mp4 and no stacked "
       "video (rgb.mp4)");
}

std::unique_ptr<PairSource> detect_source(const fs::path& directory, StackLayout layout) {
  std::error_code error;
  const bool has_left = fs::is_directory(directory / "left", error);
  const bool has_right = fs::is_directory(directory / "right", error);
  if (has_left && has_right) return open_image_folders(directory.string());
  if (has_left || has_right) {
    fail(directory.string(), has_left ? "has left/ but no right/" : "has right/ but no left/");
  }
  return detect_videos(directory, layout);
}

// A stereo video directory: a pair source, the selected frames, ground truth and rectification.
class DirectorySequence : public StereoSequence {
 public:
  DirectorySequence(const fs::path& path, const StereoInputOptions& options) {
    std::error_code error;
    const bool is_file = fs::is_regular_file(path, error);
    if (!is_file && !fs::is_directory(path, error)) fail(path.string(), "does not exist");
    root_ = is_file ? path.parent_path() : path;
    name_ = is_file ? path.stem().string() : fs::path(path).lexically_normal().filename().string();
    if (name_.empty()) name_ = fs::path(path).lexically_normal().parent_path().filename().string();
    source_ = is_file ? open_stacked_video(path.string(), options.layout)
                      : detect_source(path, options.layout);
    indices_ = select_frames(options.range, source_->count(), path.string());
    disparity_files_ =
        index_ground_truth((root_ / "disparity").string(), {".pfm", ".png", ".tiff", ".tif"});
    flow_files_ = index_ground_truth((root_ / "flow").string(), {".flo"});
    set_up_calibration(path.string(), options);
  }

  const std::string& name() const override { return name_; }
  std::size_t size() const override { return indices_.size(); }
  cv::Size image_size() const override { return source_->size(); }
  std::optional<StereoGeometry> geometry() const override { return geometry_; }

  StereoFrame read(std::size_t i) override {
    if (i >= indices_.size()) {
      throw std::out_of_range("video directory '" + root_.string() + "': frame " +
                              std::to_string(i) + " is out of range (" +
                              std::to_string(indices_.size()) + " frames)");
    }
    StereoFrame frame;
    frame.sequence = name_;
    frame.index = i;
    frame.name = source_->name(indices_[i]);
    source_->read(indices_[i], frame.left, frame.right);
    if (rectifier_) {
      cv::Mat left, right;  // cv::remap cannot work in place
      rectifier_->rectify(frame.left, frame.right, left, right);
      frame.left = left;
      frame.right = right;
    }
    frame.disparity = ground_truth(disparity_files_, frame.name, read_disparity_ground_truth);
    frame.flow = ground_truth(flow_files_, frame.name, read_flow_ground_truth);
    return frame;
  }

 private:
  void set_up_calibration(const std::string& path, const StereoInputOptions& options) {
    const std::string file = find_calibration(path, options.calibration);
    if (file.empty()) return;
    const StereoCalibration calibration = read_calibration(file);
    const cv::Size size = source_->size();
    if (is_rectified(calibration) &&
        (calibration.image_size.empty() || calibration.image_size == size)) {
      geometry_ = rectified_geometry(calibration);
      return;
    }
    auto rectifier = std::make_unique<Rectifier>(calibration, size, options.rectify);
    geometry_ = rectifier->geometry();
    if (options.rectify_enabled) rectifier_ = std::move(rectifier);
  }

  cv::Mat ground_truth(const std::map<std::string, std::string>& files, const std::string& name,
                       cv::Mat (*reader)(const std::string&)) const {
    const auto found = files.find(name);
    if (found == files.end()) return {};
    cv::Mat map = reader(found->second);
    if (map.size() != source_->size()) {
      throw std::runtime_error("ground truth '" + found->second + "': is " + size_text(map.size()) +
                               " but frames are " + size_text(source_->size()));
    }
    return map;
  }

  fs::path root_;
  std::string name_;
  std::unique_ptr<PairSource> source_;
  std::vector<std::size_t> indices_;
  std::map<std::string, std::string> disparity_files_, flow_files_;
  std::unique_ptr<Rectifier> rectifier_;
  std::optional<StereoGeometry> geometry_;
};

}  // namespace

std::string find_calibration(const std::string& path, const std::string& explicit_path) {
  if (!explicit_path.empty()) return explicit_path;
  std::error_code error;
  const fs::path directory =
      fs::is_regular_file(path, error) ? fs::path(path).parent_path() : fs::path(path);
  for (const char* name : {"calibration.yaml", "endoscope_calibration.yaml"}) {
    if (fs::is_regular_file(directory / name, error)) return (directory / name).string();
  }
  return {};
}

std::vector<std::size_t> select_frames(const FrameRange& range, std::size_t count,
                                       const std::string& what) {
  const std::string prefix = "frame range of '" + what + "': ";
  if (range.stride == 0) throw std::invalid_argument(prefix + "stride must be >= 1, got 0");
  if (range.last != 0 && range.last <= range.first) {
    throw std::invalid_argument(prefix + "last (" + std::to_string(range.last) +
                                ") must be greater than first (" + std::to_string(range.first) +
                                ")");
  }
  if (range.first >= count) {
    throw std::invalid_argument(prefix + "first frame " + std::to_string(range.first) +
                                " is past the end (" + std::to_string(count) + " frames)");
  }
  const std::size_t last = range.last == 0 ? count : std::min(range.last, count);
  std::vector<std::size_t> indices;
  for (std::size_t i = range.first; i < last; i += range.stride) indices.push_back(i);
  return indices;
}

SequencePtr open_stereo_directory(const std::string& path, const StereoInputOptions& options) {
  return std::make_unique<DirectorySequence>(fs::path(path), options);
}

}  // namespace tistsl::stages
