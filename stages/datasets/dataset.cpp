#include "stages/datasets/dataset.h"

#include <stdexcept>

namespace tistsl::stages {

namespace {

StereoSequence& sequence_at(Dataset& dataset, std::size_t i) {
  if (i >= dataset.sequences.size() || !dataset.sequences[i].sequence) {
    throw std::out_of_range(dataset.kind + " dataset '" + dataset.root + "': no sequence " +
                            std::to_string(i) + " (it has " +
                            std::to_string(dataset.sequences.size()) + ")");
  }
  return *dataset.sequences[i].sequence;
}

}  // namespace

std::vector<FrameRef> labelled_frames(const Dataset& dataset) {
  std::vector<FrameRef> frames;
  for (std::size_t s = 0; s < dataset.sequences.size(); ++s) {
    for (std::size_t index : dataset.sequences[s].labelled) frames.push_back({s, index});
  }
  return frames;
}

std::vector<ClipRef> clips(const Dataset& dataset, std::size_t length, std::size_t stride) {
  if (length == 0 || stride == 0) {
    throw std::invalid_argument("clips: length and stride must be >= 1, got " +
                                std::to_string(length) + " and " + std::to_string(stride));
  }
  std::vector<ClipRef> result;
  for (std::size_t s = 0; s < dataset.sequences.size(); ++s) {
    const SequencePtr& sequence = dataset.sequences[s].sequence;
    const std::size_t size = sequence ? sequence->size() : 0;
    for (std::size_t first = 0; first + length <= size; first += stride) {
      result.push_back({s, first, length});
    }
  }
  return result;
}

std::size_t frame_count(const Dataset& dataset) {
  std::size_t count = 0;
  for (const DatasetSequence& entry : dataset.sequences) {
    if (entry.sequence) count += entry.sequence->size();
  }
  return count;
}

StereoFrame read_frame(Dataset& dataset, const FrameRef& frame) {
  return sequence_at(dataset, frame.sequence).read(frame.index);
}

std::vector<StereoFrame> read_clip(Dataset& dataset, const ClipRef& clip) {
  StereoSequence& sequence = sequence_at(dataset, clip.sequence);
  std::vector<StereoFrame> frames;
  frames.reserve(clip.length);
  for (std::size_t i = 0; i < clip.length; ++i) frames.push_back(sequence.read(clip.first + i));
  return frames;
}

std::string describe(const Dataset& dataset) {
  return dataset.kind + " '" + dataset.root + "': " + std::to_string(dataset.sequences.size()) +
         " sequences, " + std::to_string(frame_count(dataset)) + " frames, " +
         std::to_string(labelled_frames(dataset).size()) + " labelled";
}

}  // namespace tistsl::stages
