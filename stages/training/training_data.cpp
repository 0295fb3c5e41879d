#include "stages/training/training_data.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "stages/datasets/open_dataset.h"
#include "stages/video/ground_truth.h"
#include "stages/video/image_sequence.h"
#include "stages/video/stereo_directory.h"
#include "stages/video/video_sequence.h"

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
  for (std::size_t i = 0; i < count; ++i) names.push_back(video_frame_name(i));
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

uint64_t batch_key(TrainingRng& rng) {
  return static_cast<uint64_t>(rng.integer(0, std::numeric_limits<int64_t>::max()));
}

// SplitMix64's finaliser: nearby (key, j) give unrelated seeds.
uint64_t mix(uint64_t value) {
  value = (value ^ (value >> 30)) * 0xbf58476d1ce4e5b9ULL;
  value = (value ^ (value >> 27)) * 0x94d049bb133111ebULL;
  return value ^ (value >> 31);
}

// The generator of sample j of the batch with key `key`.
TrainingRng sample_rng(uint64_t key, std::size_t j) {
  return TrainingRng(mix(mix(key) + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(j) + 1)));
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

std::vector<KeyframeClip> keyframe_clips(const Dataset& dataset, std::size_t length) {
  std::vector<KeyframeClip> result;
  if (length == 0) return result;
  for (const FrameRef& frame : labelled_frames(dataset)) {
    const SequencePtr& sequence = dataset.sequences[frame.sequence].sequence;
    const std::size_t size = sequence ? sequence->size() : 0;
    if (size < length) continue;
    if (frame.index + 1 >= length) {
      result.push_back({{frame.sequence, frame.index + 1 - length, length}, false});
    } else {
      result.push_back({{frame.sequence, frame.index, length}, true});
    }
  }
  return result;
}

TrainingSampler::TrainingSampler(const Dataset& dataset, std::size_t clip_length)
    : labelled_(labelled_frames(dataset)) {
  if (clip_length > 0) clips_ = clips(dataset, clip_length, 1);
  keyframe_clips_ = keyframe_clips(dataset, clip_length);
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

KeyframeClip TrainingSampler::keyframe_clip(TrainingRng& rng) const {
  if (keyframe_clips_.empty()) {
    throw std::logic_error("training sampler: no keyframe clip to draw");
  }
  return keyframe_clips_[static_cast<std::size_t>(
      rng.integer(0, static_cast<int64_t>(keyframe_clips_.size())))];
}

BatchShard batch_shard(std::size_t per_process, int rank) {
  if (rank < 0)
    throw std::invalid_argument("batch shard: rank must be >= 0, got " + std::to_string(rank));
  return {static_cast<std::size_t>(rank) * per_process, per_process};
}

namespace {

// The samples of `shard`, each made by draw(its own generator) from one batch key of `rng`.
template <typename Draw>
auto draw_shard(TrainingRng& rng, BatchShard shard, Draw draw) {
  std::vector<decltype(draw(rng))> samples;
  if (shard.count == 0) return samples;
  const uint64_t key = batch_key(rng);
  for (std::size_t j = shard.first; j < shard.first + shard.count; ++j) {
    TrainingRng sample = sample_rng(key, j);
    samples.push_back(draw(sample));
  }
  return samples;
}

}  // namespace

std::vector<TrainingPair> draw_pairs(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, BatchShard shard,
                                     const AugmentOptions& options) {
  return draw_shard(rng, shard, [&](TrainingRng& sample) {
    return augment_pair(read_frame(dataset, sampler.labelled(sample)), sample, options);
  });
}

std::vector<TrainingClip> draw_clips(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, BatchShard shard,
                                     const AugmentOptions& options) {
  return draw_shard(rng, shard, [&](TrainingRng& sample) {
    return augment_clip(read_clip(dataset, sampler.clip(sample)), sample, options);
  });
}

std::vector<TrainingClip> draw_keyframe_clips(Dataset& dataset, const TrainingSampler& sampler,
                                              TrainingRng& rng, BatchShard shard,
                                              const AugmentOptions& options) {
  // No teacher labels keyframe clips (their ground truth does), so no whole frames for it.
  AugmentOptions keyframe_options = options;
  keyframe_options.full_frame_teacher = false;
  return draw_shard(rng, shard, [&](TrainingRng& sample) {
    const KeyframeClip drawn = sampler.keyframe_clip(sample);
    std::vector<StereoFrame> frames = read_clip(dataset, drawn.clip);
    if (drawn.reversed) std::reverse(frames.begin(), frames.end());
    return augment_clip(frames, sample, keyframe_options);
  });
}

std::vector<TrainingPair> draw_pairs(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options) {
  return draw_pairs(dataset, sampler, rng, BatchShard{0, count}, options);
}

std::vector<TrainingClip> draw_clips(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options) {
  return draw_clips(dataset, sampler, rng, BatchShard{0, count}, options);
}

}  // namespace tistsl::stages
