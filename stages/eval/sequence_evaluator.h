// Evaluation of disparity sequences under one protocol: frames streamed in, per-frame,
// per-sequence and summary values out. This is the entry point `tistsl eval` and the protocol
// runners use; it never reads files.
//
// CODD (the paper's protocol): per-frame EPE/bad3 (disparity_metrics.h), per-pair TEPE values,
// each sequence's value the mean over its frames (pairs) that have valid pixels, the summary the
// unweighted mean over sequences. DynamicStereo: dynamic_stereo_metrics.h. Depth MAE (both
// protocols, when DepthOptions are given): per frame depth_metrics.h with the ground-truth depth
// f * B / g, sequence = mean over frames that pass the coverage rule, summary = mean over
// sequences. Confidence (both protocols, when ConfidenceOptions are given): each sequence pools
// all its pixels (confidence_metrics.h), the summary is the unweighted mean over sequences under
// either protocol. Sequences without any valid frame (pair) leave that key out of the summary.
// Threading: a SequenceEvaluator is not thread-safe; evaluate sequences on separate instances.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "stages/eval/confidence_metrics.h"
#include "stages/eval/depth_metrics.h"
#include "stages/eval/disparity_metrics.h"
#include "stages/eval/dynamic_stereo_metrics.h"

namespace tistsl::stages {

enum class EvalProtocol { kCodd, kDynamicStereo };

// "codd" or "dynamicstereo"; throws std::invalid_argument naming the accepted values otherwise.
EvalProtocol parse_eval_protocol(const std::string& name);
std::string protocol_name(EvalProtocol protocol);

struct EvaluationOptions {
  EvalProtocol protocol = EvalProtocol::kCodd;
  CoddOptions codd;                             // used by kCodd
  DynamicStereoOptions dynamic_stereo;          // used by kDynamicStereo
  std::optional<DepthOptions> depth;            // SCARED depth MAE when set
  std::optional<ConfidenceOptions> confidence;  // confidence metrics when set (W given per frame)
};

struct SequenceMetrics {
  std::string name;
  std::size_t frame_count = 0;
  std::vector<FrameErrors> frames;        // one per frame
  std::vector<PairErrors> pairs;          // pairs[i] = frames (i, i+1); pixels 0 = skipped
  MetricValues values;                    // the six sequence values
  std::vector<DepthErrors> depth_frames;  // one per frame when depth is evaluated
  double depth_mae_mm = kUndefined;       // mean over frames with a defined MAE
  ConfidenceValues confidence;            // pooled over the frames when confidence is evaluated
};

// One sequence, frames in order.
class SequenceEvaluator {
 public:
  SequenceEvaluator(std::string name, EvaluationOptions options);

  // Adds the next frame: CV_32FC1 prediction and ground-truth disparity (px) of the sequence's
  // one size, and the forward flow (CV_32FC2, px) from this frame to the next, or an empty matrix
  // for zero flow (used by CODD only; the last frame's flow is ignored), and the confidence W
  // (CV_32FC1 in [0, 1]) exactly when the options evaluate confidence. Throws
  // std::invalid_argument for other types or sizes, a missing or unexpected confidence map, or
  // as the metric functions.
  void add(const cv::Mat& prediction, const cv::Mat& ground_truth,
           const cv::Mat& forward_flow = cv::Mat(), const cv::Mat& confidence = cv::Mat());

  std::size_t frames() const { return frames_; }
  // The sequence's values so far (all frames added). Throws std::logic_error with no frame.
  SequenceMetrics result() const;

 private:
  std::string name_;
  EvaluationOptions options_;
  std::size_t frames_ = 0;
  cv::Mat previous_prediction_, previous_truth_, previous_flow_;
  std::vector<FrameErrors> frame_errors_;
  std::vector<PairErrors> pair_errors_;
  std::vector<DepthErrors> depth_errors_;
  std::optional<DynamicStereoAccumulator> dynamic_stereo_;
  std::optional<ConfidenceAccumulator> confidence_;
};

struct EvaluationResult {
  EvalProtocol protocol = EvalProtocol::kCodd;
  std::vector<SequenceMetrics> sequences;
  MetricValues summary;
  double depth_mae_mm = kUndefined;  // mean over sequences that define it
  bool has_depth = false;            // depth MAE was evaluated
  ConfidenceValues confidence;       // per key the mean over sequences defining it; pixels 0
  bool has_confidence = false;       // confidence was evaluated
};

// Gathers sequences into a result with the protocol's summary (see above).
EvaluationResult summarize(std::vector<SequenceMetrics> sequences, EvalProtocol protocol,
                           bool has_depth, bool has_confidence = false);

// Mean of the defined (non-NaN) values; NaN when there is none.
double mean_of_defined(const std::vector<double>& values);

}  // namespace tistsl::stages
