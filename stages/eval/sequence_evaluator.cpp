#include "stages/eval/sequence_evaluator.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "stages/geometry/depth.h"

namespace tistsl::stages {

namespace {

MetricValues codd_sequence_values(const std::vector<FrameErrors>& frames,
                                  const std::vector<PairErrors>& pairs) {
  std::vector<double> epe, bad3, tepe, tepe_bad3, tepe_r, tepe_r_bad100;
  for (const FrameErrors& frame : frames) {
    if (frame.pixels == 0) continue;  // a frame without valid ground truth is skipped
    epe.push_back(frame.epe_px);
    bad3.push_back(frame.bad3_pct);
  }
  for (const PairErrors& pair : pairs) {
    if (pair.pixels == 0) continue;  // a pair whose mask is empty is skipped
    tepe.push_back(pair.tepe_px);
    tepe_bad3.push_back(pair.tepe_bad3_pct);
    tepe_r.push_back(pair.tepe_r);
    tepe_r_bad100.push_back(pair.tepe_r_bad100_pct);
  }
  return {mean_of_defined(epe),       mean_of_defined(bad3),   mean_of_defined(tepe),
          mean_of_defined(tepe_bad3), mean_of_defined(tepe_r), mean_of_defined(tepe_r_bad100)};
}

}  // namespace

EvalProtocol parse_eval_protocol(const std::string& name) {
  if (name == "codd") return EvalProtocol::kCodd;
  if (name == "dynamicstereo") return EvalProtocol::kDynamicStereo;
  throw std::invalid_argument("protocol must be codd or dynamicstereo, got '" + name + "'");
}

std::string protocol_name(EvalProtocol protocol) {
  return protocol == EvalProtocol::kCodd ? "codd" : "dynamicstereo";
}

double mean_of_defined(const std::vector<double>& values) {
  double sum = 0.0;
  std::size_t count = 0;
  for (const double value : values) {
    if (std::isnan(value)) continue;
    sum += value;
    ++count;
  }
  return count == 0 ? kUndefined : sum / static_cast<double>(count);
}

SequenceEvaluator::SequenceEvaluator(std::string name, EvaluationOptions options)
    : name_(std::move(name)), options_(std::move(options)) {
  if (options_.protocol == EvalProtocol::kDynamicStereo) {
    dynamic_stereo_.emplace(options_.dynamic_stereo);
  }
  if (options_.confidence) confidence_.emplace(*options_.confidence);
}

void SequenceEvaluator::add(const cv::Mat& prediction, const cv::Mat& ground_truth,
                            const cv::Mat& forward_flow, const cv::Mat& confidence) {
  const std::string frame = "sequence '" + name_ + "': frame " + std::to_string(frames_);
  if (!previous_truth_.empty() && ground_truth.size() != previous_truth_.size()) {
    throw std::invalid_argument(frame + " has another size than frame 0");
  }
  if (confidence_.has_value() == confidence.empty()) {
    throw std::invalid_argument(frame + (confidence_ ? " has no confidence map"
                                                     : " has a confidence map but confidence "
                                                       "is not evaluated"));
  }
  if (dynamic_stereo_) {
    dynamic_stereo_->add(prediction, ground_truth);
  } else {
    frame_errors_.push_back(codd_frame_errors(prediction, ground_truth, options_.codd));
    if (frames_ > 0) {
      pair_errors_.push_back(codd_pair_errors(previous_prediction_, previous_truth_, prediction,
                                              ground_truth, previous_flow_, options_.codd));
    }
  }
  if (options_.depth) {
    const cv::Mat truth_depth =
        disparity_to_depth(ground_truth, options_.depth->focal_px, options_.depth->baseline);
    depth_errors_.push_back(depth_errors(prediction, truth_depth, *options_.depth));
  }
  if (confidence_) confidence_->add(prediction, ground_truth, confidence);
  // Deep copies: callers may reuse their buffers for the next frame.
  previous_prediction_ = prediction.clone();
  previous_truth_ = ground_truth.clone();
  previous_flow_ = forward_flow.clone();
  ++frames_;
}

SequenceMetrics SequenceEvaluator::result() const {
  if (frames_ == 0) throw std::logic_error("sequence '" + name_ + "' has no frames");
  SequenceMetrics metrics;
  metrics.name = name_;
  metrics.frame_count = frames_;
  if (dynamic_stereo_) {
    metrics.frames = dynamic_stereo_->frame_errors();
    metrics.pairs = dynamic_stereo_->pair_errors();
    metrics.values = dynamic_stereo_->values();
  } else {
    metrics.frames = frame_errors_;
    metrics.pairs = pair_errors_;
    metrics.values = codd_sequence_values(frame_errors_, pair_errors_);
  }
  metrics.depth_frames = depth_errors_;
  std::vector<double> maes;
  for (const DepthErrors& depth : depth_errors_) maes.push_back(depth.mae);
  metrics.depth_mae_mm = mean_of_defined(maes);
  if (confidence_) metrics.confidence = confidence_->values();
  return metrics;
}

EvaluationResult summarize(std::vector<SequenceMetrics> sequences, EvalProtocol protocol,
                           bool has_depth, bool has_confidence) {
  EvaluationResult result;
  result.protocol = protocol;
  result.has_depth = has_depth;
  result.has_confidence = has_confidence;
  result.sequences = std::move(sequences);
  std::vector<MetricValues> values;
  std::vector<std::size_t> lengths;
  std::vector<double> maes;
  for (const SequenceMetrics& sequence : result.sequences) {
    values.push_back(sequence.values);
    lengths.push_back(sequence.frame_count);
    maes.push_back(sequence.depth_mae_mm);
  }
  if (protocol == EvalProtocol::kDynamicStereo) {
    result.summary = length_weighted_mean(values, lengths);
  } else {
    for (std::size_t key = 0; key < metric_keys().size(); ++key) {
      std::vector<double> column;
      for (const MetricValues& v : values) column.push_back(metric_value(v, key));
      metric_value(result.summary, key) = mean_of_defined(column);
    }
  }
  result.depth_mae_mm = mean_of_defined(maes);
  // Unweighted under both protocols: a sequence is one data set whose confidence is judged.
  for (std::size_t key = 0; key < confidence_keys().size(); ++key) {
    std::vector<double> column;
    for (const SequenceMetrics& s : result.sequences) {
      column.push_back(confidence_value(s.confidence, key));
    }
    confidence_value(result.confidence, key) = mean_of_defined(column);
  }
  return result;
}

}  // namespace tistsl::stages
