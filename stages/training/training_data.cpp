#include "stages/training/training_data.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <utility>

#include "stages/datasets/open_dataset.h"
#include "stages/video/ground_truth.h"
#include "stages/video/image_sequence.h"
#include "stages/video/stereo_directory.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

// The frame names open_stereo_directory gives a directory opened without a frame range: the left
// images' stems, or "frame_%06d" for videos.
std::vector<std::string> directory_frame_names(const std::string& root, std::size_t count) {
  std::vector<std::string> names;
  std::error_code error;
  if (fs::is_directory(fs::path(root) / "left", error)) {
    for (const std::string& file : list_image_files((fs::path(root) / "left").string())) {
      names.push_back(fs::path(file).stem().string());
    }
    return names;
  }
  char name[32];
  for (std::size_t i = 0; i < count; ++i) {
    std::snprintf(name, sizeof(name), "frame_%06zu", i);
    names.emplace_back(name);
  }
  return names;
}

Dataset open_directory(const std::string& root) {
  Dataset dataset;
  dataset.kind = "directory";
  dataset.root = root;
  DatasetSequence entry;
  entry.sequence = open_stereo_directory(root);
  const auto ground_truth = index_ground_truth((fs::path(root) / "disparity").string(),
                                               {".pfm", ".png", ".tiff", ".tif"});
  const std::vector<std::string> names = directory_frame_names(root, entry.sequence->size());
  for (std::size_t i = 0; i < names.size() && i < entry.sequence->size(); ++i) {
    if (ground_truth.count(names[i]) != 0) entry.labelled.push_back(i);
  }
  dataset.sequences.push_back(std::move(entry));
  return dataset;
}

Dataset open_auto(const std::string& root) {
  std::string dataset_error;
  try {
    return open_dataset(root, detect_dataset_kind(root));
  } catch (const std::runtime_error& error) {
    dataset_error = error.what();
  }
  try {
    return open_directory(root);
  } catch (const std::runtime_error& error) {
    throw std::runtime_error("training data '" + root + "': not a dataset (" + dataset_error +
                             ") nor a stereo video directory (" + error.what() + ")");
  }
}

Dataset open_one(const std::string& root, const std::string& kind) {
  if (kind == "auto") return open_auto(root);
  if (kind == "directory") return open_directory(root);
  return open_dataset(root, kind);
}

}  // namespace

std::vector<std::string> training_data_kinds() {
  std::vector<std::string> kinds{"auto", "directory"};
  for (const std::string& kind : dataset_kinds()) kinds.push_back(kind);
  return kinds;
}

Dataset open_training_data(const std::vector<std::string>& roots, const std::string& kind) {
  const std::vector<std::string> kinds = training_data_kinds();
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
    std::string accepted;
    for (const std::string& name : kinds) accepted += (accepted.empty() ? "" : ", ") + name;
    throw std::invalid_argument("--dataset must be one of " + accepted + ", got '" + kind + "'");
  }
  if (roots.empty()) throw std::invalid_argument("--data names no folder");
  Dataset merged;
  for (const std::string& root : roots) {
    Dataset dataset = open_one(root, kind);
    merged.kind += (merged.kind.empty() ? "" : "+") + dataset.kind;
    merged.root += (merged.root.empty() ? "" : ",") + root;
    for (DatasetSequence& entry : dataset.sequences) merged.sequences.push_back(std::move(entry));
  }
  return merged;
}

TrainingSampler::TrainingSampler(const Dataset& dataset, std::size_t clip_length)
    : labelled_(labelled_frames(dataset)) {
  if (clip_length > 0) clips_ = clips(dataset, clip_length, 1);
}

FrameRef TrainingSampler::labelled(TrainingRng& rng) const {
  if (labelled_.empty()) throw std::logic_error("training sampler: no labelled frame to draw");
  return labelled_[static_cast<std::size_t>(
      rng.integer(0, static_cast<int64_t>(labelled_.size())))];
}

ClipRef TrainingSampler::clip(TrainingRng& rng) const {
  if (clips_.empty()) throw std::logic_error("training sampler: no clip to draw");
  return clips_[static_cast<std::size_t>(rng.integer(0, static_cast<int64_t>(clips_.size())))];
}

std::vector<TrainingPair> draw_pairs(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options) {
  std::vector<TrainingPair> pairs;
  for (std::size_t i = 0; i < count; ++i) {
    pairs.push_back(augment_pair(read_frame(dataset, sampler.labelled(rng)), rng, options));
  }
  return pairs;
}

std::vector<TrainingClip> draw_clips(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options) {
  std::vector<TrainingClip> result;
  for (std::size_t i = 0; i < count; ++i) {
    result.push_back(augment_clip(read_clip(dataset, sampler.clip(rng)), rng, options));
  }
  return result;
}

}  // namespace tistsl::stages
