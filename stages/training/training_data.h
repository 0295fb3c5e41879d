// Training data: the folders given to `tistsl train --data`, opened as one Dataset, and the
// random choice of labelled frames and clips for each step.
//
// Sampling is uniform with replacement and draws from the caller's TrainingRng, so the data
// order resumes exactly from a checkpoint. Not thread-safe (Dataset reads are stateful).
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

// Chooses labelled frames and clips of `clip_length` consecutive frames (stride 1).
class TrainingSampler {
 public:
  // clip_length 0 = the run needs no clips.
  TrainingSampler(const Dataset& dataset, std::size_t clip_length);

  std::size_t labelled_count() const { return labelled_.size(); }
  std::size_t clip_count() const { return clips_.size(); }
  // A uniformly drawn labelled frame / clip; throws std::logic_error when there is none.
  FrameRef labelled(TrainingRng& rng) const;
  ClipRef clip(TrainingRng& rng) const;

 private:
  std::vector<FrameRef> labelled_;
  std::vector<ClipRef> clips_;
};

// `count` labelled frames drawn by `sampler` and augmented (augment_pair), in draw order.
std::vector<TrainingPair> draw_pairs(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options);
// `count` clips drawn by `sampler` and augmented (augment_clip), in draw order.
std::vector<TrainingClip> draw_clips(Dataset& dataset, const TrainingSampler& sampler,
                                     TrainingRng& rng, std::size_t count,
                                     const AugmentOptions& options);

}  // namespace tistsl::stages
