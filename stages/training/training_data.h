// Training data: the folders given to `tistsl train --data`, opened as one Dataset, and the
// random choice of labelled frames and clips for each step.
//
// Sampling is uniform with replacement. Each draw_* call takes one 63-bit batch key from the
// caller's TrainingRng, and sample j of that batch draws its frame and augmentation from its own
// generator seeded by (key, j): the data order resumes exactly from a checkpoint (the TrainingRng
// state), and data-parallel processes that draw disjoint shards of the same global batch see
// exactly the samples one process drawing the whole batch sees. Not thread-safe (Dataset reads
// are stateful).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "stages/datasets/dataset.h"
#include "stages/training/augmentation.h"
#include "stages/training/training_rng.h"

namespace tistsl::stages {

// The kinds `--dataset` accepts: "auto", "directory" and open_dataset's kinds.
std::vector<std::string> training_data_kinds();

// Opens every root and merges their sequences into one Dataset (kind = the kinds joined by '+',
// root = the roots joined by ','). Per root: "directory" opens a stereo video directory
// (open_stereo_directory; frames with a disparity/ file are labelled); "auto" detects a dataset
// layout (detect_dataset_kind) and otherwise takes it as a stereo video directory; any other
// kind goes to open_dataset. Throws std::invalid_argument for an unknown kind or no roots, and
// std::runtime_error("training data 'ROOT': ...") when a root opens as neither.
Dataset open_training_data(const std::vector<std::string>& roots, const std::string& kind);

// A clip whose last frame, in the order the network sees it, is a labelled frame: the keyframe
// with the clip_length - 1 frames before it, or, when the keyframe is too close to the start of
// its sequence, the frames after it in reverse time order (FVP on a reversed clip is BVP, which
// the same weights serve).
struct KeyframeClip {
  ClipRef clip;           // the frames in time order
  bool reversed = false;  // the network sees them last to first
};

// The keyframe clip of every labelled frame of a sequence with at least `length` frames.
std::vector<KeyframeClip> keyframe_clips(const Dataset& dataset, std::size_t length);

// Chooses labelled frames, clips of `clip_length` consecutive frames (stride 1) and keyframe
// clips of the same length.
class TrainingSampler {
 public:
  // clip_length 0 = the run needs no clips.
  TrainingSampler(const Dataset& dataset, std::size_t clip_length);

  std::size_t labelled_count() const { return labelled_.size(); }
  std::size_t clip_count() const { return clips_.size(); }
  std::size_t keyframe_clip_count() const { return keyframe_clips_.size(); }
  // A uniformly drawn labelled frame / clip / keyframe clip; throws std::logic_error when there
  // is none.
  FrameRef labelled(TrainingRng& rng) const;
  ClipRef clip(TrainingRng& rng) const;
  KeyframeClip keyframe_clip(TrainingRng& rng) const;

 private:
  std::vector<FrameRef> labelled_;
  std::vector<ClipRef> clips_;
  std::vector<KeyframeClip> keyframe_clips_;
};

// The samples [first, first + count) of a step's global batch that one process draws.
struct BatchShard {
  std::size_t first = 0;
  std::size_t count = 0;
};

// The shard of process `rank` when every process draws `per_process` samples:
// [rank * per_process, (rank + 1) * per_process). Throws std::invalid_argument for rank < 0.
BatchShard batch_shard(std::size_t per_process, int rank);

// Shard `shard` of a batch of labelled frames drawn by `sampler` and augmented (augment_pair), in
// sample order. Takes one batch key from `rng` (none when shard.count is 0), whatever the shard.
std::vector<TrainingPair> draw_pairs(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, BatchShard shard,
                                     const AugmentOptions& options);
// The same for clips (augment_clip).
std::vector<TrainingClip> draw_clips(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, BatchShard shard,
                                     const AugmentOptions& options);
// The same for keyframe clips: frames in the order the network sees them, each with its ground
// truth (TrainingClip::disparity / valid).
std::vector<TrainingClip> draw_keyframe_clips(Dataset& dataset, const TrainingSampler& sampler,
                                              TrainingRng& rng, BatchShard shard,
                                              const AugmentOptions& options);
// The whole batch: samples 0..count-1 (BatchShard{0, count}).
std::vector<TrainingPair> draw_pairs(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options);
std::vector<TrainingClip> draw_clips(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options);

}  // namespace tistsl::stages
