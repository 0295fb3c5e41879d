// The one type every dataset adapter returns, for training and evaluation alike.
//
// A Dataset is a name and a list of stereo sequences (StereoSequence, so the pipeline reads them
// like any other input). Each sequence carries the indices of its frames that have disparity
// ground truth, known from the layout without decoding anything. From that:
//   - supervised training and evaluation take labelled_frames() (every labelled (sequence, index));
//   - video training takes clips() of T consecutive frames (T = 4 in the paper), labelled or not;
//   - sequence-level evaluation walks the sequences and reads ground truth where present.
// A SCARED keyframe is a 1-frame labelled sequence beside its unlabelled video; a KITTI scene is a
// sequence of its frames (_10 labelled, _11 not); a Middlebury scene is a 1-frame sequence.
//
// Threading: a Dataset is not thread-safe (its sequences decode statefully); the reference lists
// are plain values and may be shared.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "stages/video/stereo_sequence.h"

namespace tistsl::stages {

struct DatasetSequence {
  SequencePtr sequence;
  std::vector<std::size_t> labelled;  // indices of frames with ground truth, increasing
};

struct Dataset {
  std::string
      kind;  // adapter that opened it: "middlebury", "kitti", "sceneflow", "hamlyn", "scared"
  std::string root;  // folder it was opened from
  std::vector<DatasetSequence> sequences;
};

// A frame of a dataset: sequences[sequence], frame `index`.
struct FrameRef {
  std::size_t sequence = 0;
  std::size_t index = 0;
};

// `length` consecutive frames of sequences[sequence] starting at `first`.
struct ClipRef {
  std::size_t sequence = 0;
  std::size_t first = 0;
  std::size_t length = 0;
};

// Every labelled frame, in sequence order then index order.
std::vector<FrameRef> labelled_frames(const Dataset& dataset);

// Clips of `length` consecutive frames whose first frames are `stride` apart (stride = length:
// non-overlapping), in every sequence with at least `length` frames. Throws
// std::invalid_argument when length or stride is 0.
std::vector<ClipRef> clips(const Dataset& dataset, std::size_t length, std::size_t stride = 1);

// Total number of frames over all sequences.
std::size_t frame_count(const Dataset& dataset);

// Reads one frame / the frames of a clip in order. Throws std::out_of_range for a reference
// outside the dataset, or as StereoSequence::read.
StereoFrame read_frame(Dataset& dataset, const FrameRef& frame);
std::vector<StereoFrame> read_clip(Dataset& dataset, const ClipRef& clip);

// One line for logs: "kitti 'ROOT': 200 sequences, 400 frames, 200 labelled".
std::string describe(const Dataset& dataset);

}  // namespace tistsl::stages
