#include "stages/datasets/scared.h"

#include <algorithm>
#include <map>
#include <memory>

#include "stages/datasets/file_pair_sequence.h"
#include "stages/datasets/layout.h"
#include "stages/geometry/calibration.h"
#include "stages/geometry/scared_depth.h"
#include "stages/io/image_file.h"
#include "stages/video/stereo_directory.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

const char* const kKind = "SCARED";
const char* const kCalibration = "endoscope_calibration.yaml";

// The rectified video of a keyframe under the dataset's sequence name, with ground truth from
// per-frame point maps where given.
class ScaredVideoSequence final : public StereoSequence {
 public:
  ScaredVideoSequence(std::string name, SequencePtr video, std::map<std::size_t, std::string> truth,
                      std::shared_ptr<const Rectifier> rectifier)
      : name_(std::move(name)),
        video_(std::move(video)),
        truth_(std::move(truth)),
        rectifier_(std::move(rectifier)) {}

  const std::string& name() const override { return name_; }
  std::size_t size() const override { return video_->size(); }
  cv::Size image_size() const override { return video_->image_size(); }
  std::optional<StereoGeometry> geometry() const override { return video_->geometry(); }

  StereoFrame read(std::size_t i) override {
    StereoFrame frame = video_->read(i);
    frame.sequence = name_;
    const auto truth = truth_.find(i);
    if (truth != truth_.end()) {
      frame.disparity =
          scared_points_to_disparity(read_scared_point_map(truth->second), *rectifier_);
    }
    return frame;
  }

 private:
  std::string name_;
  SequencePtr video_;
  std::map<std::size_t, std::string> truth_;  // video frame index -> point-map TIFF
  std::shared_ptr<const Rectifier> rectifier_;
};

bool is_keyframe(const fs::path& dir) {
  return is_file(dir / kCalibration) &&
         (is_file(dir / "Left_Image.png") || is_file(dir / "data" / "rgb.mp4"));
}

void find_keyframes(const fs::path& dir, int levels, std::vector<fs::path>& found) {
  if (is_keyframe(dir)) {
    found.push_back(dir);
    return;
  }
  if (levels == 0) return;
  for (const fs::path& child : list_dirs(dir)) find_keyframes(child, levels - 1, found);
}

bool selected(const std::vector<int>& wanted, std::optional<int> number) {
  if (wanted.empty()) return true;
  return number && std::find(wanted.begin(), wanted.end(), *number) != wanted.end();
}

// "dataset_N/keyframe_M", or the keyframe folder's name when its parent is not dataset_N.
std::string keyframe_name(const fs::path& dir) {
  const std::string parent = dir.parent_path().filename().string();
  const std::string own = dir.filename().string();
  return numbered_name(parent, "dataset_") ? parent + "/" + own : own;
}

// Video frame index -> point map, from data/scene_points/ or data/ files scene_pointsNNNNNN.tiff.
std::map<std::size_t, std::string> scene_points(const fs::path& keyframe) {
  std::map<std::size_t, std::string> found;
  for (const fs::path& dir : {keyframe / "data" / "scene_points", keyframe / "data"}) {
    for (const fs::path& file : list_files(dir, {".tiff", ".tif"})) {
      const std::optional<int> number = numbered_name(file.stem().string(), "scene_points");
      if (number) found.emplace(static_cast<std::size_t>(*number), file.string());
    }
  }
  return found;
}

DatasetSequence open_keyframe_pair(const fs::path& dir, const StereoCalibration& calibration,
                                   const ScaredOptions& options) {
  const std::string name = keyframe_name(dir);
  const cv::Size size = read_bgr_image((dir / "Left_Image.png").string()).size();
  auto rectifier = std::make_shared<const Rectifier>(calibration, size, options.rectify);
  std::string frame_name = name;
  std::replace(frame_name.begin(), frame_name.end(), '/', '_');
  FilePair pair{frame_name, (dir / "Left_Image.png").string(), (dir / "Right_Image.png").string(),
                ""};
  if (is_file(dir / "left_depth_map.tiff")) pair.disparity = (dir / "left_depth_map.tiff").string();
  FilePairOptions sequence_options;
  sequence_options.geometry = rectifier->geometry();
  sequence_options.rectifier = rectifier;
  sequence_options.read_disparity = [rectifier](const std::string& path) {
    return scared_points_to_disparity(read_scared_point_map(path), *rectifier);
  };
  return to_dataset_sequence(std::make_unique<FilePairSequence>(name, std::vector<FilePair>{pair},
                                                                std::move(sequence_options)));
}

DatasetSequence open_keyframe_video(const fs::path& dir, const StereoCalibration& calibration,
                                    const ScaredOptions& options) {
  StereoInputOptions input;
  input.range.last = options.max_video_frames;
  input.layout = StackLayout::kTopBottom;
  input.calibration = (dir / kCalibration).string();
  input.rectify = options.rectify;
  SequencePtr video = open_stereo_directory((dir / "data" / "rgb.mp4").string(), input);
  DatasetSequence entry;
  std::map<std::size_t, std::string> truth;
  std::shared_ptr<const Rectifier> rectifier;
  if (options.video_ground_truth) {
    for (const auto& [index, path] : scene_points(dir)) {
      if (index >= video->size()) continue;
      truth.emplace(index, path);
      entry.labelled.push_back(index);
    }
    if (!truth.empty()) {
      rectifier =
          std::make_shared<const Rectifier>(calibration, video->image_size(), options.rectify);
    }
  }
  entry.sequence = std::make_unique<ScaredVideoSequence>(
      keyframe_name(dir) + "/video", std::move(video), std::move(truth), std::move(rectifier));
  return entry;
}

}  // namespace

std::vector<int> scared_paper_subjects() { return {1, 2, 3, 6, 7}; }

bool looks_like_scared(const std::string& root) {
  std::vector<fs::path> found;
  find_keyframes(normal_path(root), 3, found);
  return !found.empty();
}

Dataset open_scared(const std::string& root, const ScaredOptions& options) {
  std::vector<fs::path> keyframes;
  find_keyframes(normal_path(root), 3, keyframes);
  if (keyframes.empty()) {
    fail_dataset(kKind, root,
                 "no keyframe folder (expected dataset_N/keyframe_M/ with " +
                     std::string(kCalibration) +
                     " and Left_Image.png or data/rgb.mp4, up to three levels down)");
  }
  Dataset dataset;
  dataset.kind = "scared";
  dataset.root = root;
  for (const fs::path& dir : keyframes) {
    if (!selected(options.subjects,
                  numbered_name(dir.parent_path().filename().string(), "dataset_")) ||
        !selected(options.keyframes, numbered_name(dir.filename().string(), "keyframe_"))) {
      continue;
    }
    const StereoCalibration calibration = read_calibration((dir / kCalibration).string());
    if (is_file(dir / "Left_Image.png")) {
      dataset.sequences.push_back(open_keyframe_pair(dir, calibration, options));
    }
    if (options.video && is_file(dir / "data" / "rgb.mp4")) {
      dataset.sequences.push_back(open_keyframe_video(dir, calibration, options));
    }
  }
  if (dataset.sequences.empty()) {
    fail_dataset(kKind, root,
                 "no keyframe left after selecting subjects and keyframes (found " +
                     std::to_string(keyframes.size()) + ")");
  }
  return dataset;
}

}  // namespace tistsl::stages
