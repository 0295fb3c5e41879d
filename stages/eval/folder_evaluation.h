// Evaluation of disparity folders (what `tistsl eval` and the protocol runners point at):
// predictions and ground truth as one sub-folder per sequence (or one sequence's frames directly,
// eval_inputs.h), optional forward flow (.flo, file N = flow from frame N to N+1), paired by
// sequence name and by frame position in natural order, and optional confidence maps paired by
// sequence name and frame file name. Frames are read one at a time, so long sequences need little
// memory. Stateless, thread-safe for distinct outputs.
#pragma once

#include <cstddef>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stages/eval/sequence_evaluator.h"

namespace tistsl::stages {

struct SequenceFiles {
  std::string name;
  std::vector<std::string> predictions;    // one per frame
  std::vector<std::string> ground_truths;  // one per frame
  std::vector<std::string> flows;          // empty (zero flow) or >= frames - 1
  std::vector<std::string> confidences;    // empty (none) or one per frame
};

// Pairs up the sequences of the folders (`flow_folder` may be empty). When both folders hold
// frames directly they form one sequence named after the prediction folder. Throws
// std::runtime_error with one line when a folder is missing or empty, when the two hold different
// sequence names ("predictions and ground truth hold different sequences: ..."), when a
// sequence's frame counts differ ("sequence 'x': 5 predictions but 4 ground-truth frames") or
// when its flow has fewer than frames - 1 files.
std::vector<SequenceFiles> match_sequence_files(const std::string& prediction_folder,
                                                const std::string& truth_folder,
                                                const std::string& flow_folder = "");

// Sets the confidences of every sequence from `folder` (one sub-folder per sequence, or one
// sequence's frames directly when there is one sequence; .png or .pfm, eval_inputs.h): the
// prediction 'x/0007.pfm' takes 'FOLDER/x/0007.png' or '0007.pfm'; other files are ignored.
// Throws std::runtime_error with one line when the folder is missing or empty, holds no such
// sequence ("confidence folder 'c': no sequence 'x'"), or a frame has no file or two ("sequence
// 'x' frame 3: no confidence file 'c/x/0007.png' or '.pfm' for prediction 'p/x/0007.pfm'").
void match_confidence_files(const std::string& folder, std::vector<SequenceFiles>* sequences);

// Called for every frame read: the sequence, the frame index, prediction and ground truth.
using FrameObserver =
    std::function<void(const SequenceFiles&, std::size_t, const cv::Mat&, const cv::Mat&)>;

// Reads and evaluates one sequence (flows only under CODD; DynamicStereo is pixel-aligned). Throws
// std::runtime_error naming the files when a file cannot be read, when a prediction and its ground
// truth differ in size ("sequence 'x' frame 3: prediction 'a.pfm' is 10x20 but ground truth 'b.pfm'
// is 12x20"), when a flow or confidence map has another size or a frame's size differs from frame
// 0's, and with the file names prefixed to metric errors. Confidence files are read when
// options.confidence is set (then every sequence needs them).
SequenceMetrics evaluate_sequence_files(const SequenceFiles& files,
                                        const EvaluationOptions& options,
                                        const FrameObserver& observer = {});

// Every sequence, then the protocol's summary.
EvaluationResult evaluate_sequence_files(const std::vector<SequenceFiles>& sequences,
                                         const EvaluationOptions& options,
                                         const FrameObserver& observer = {});

}  // namespace tistsl::stages
