#include "stages/eval/folder_evaluation.h"

#include <stdexcept>

#include "stages/eval/eval_inputs.h"
#include "stages/io/flo.h"

namespace tistsl::stages {

namespace {

std::string size_text(const cv::Mat& map) {
  return std::to_string(map.cols) + "x" + std::to_string(map.rows);
}

std::string names_of(const std::vector<FileSequence>& sequences) {
  std::string names;
  for (const FileSequence& s : sequences) names += (names.empty() ? "" : ", ") + s.name;
  return "[" + names + "]";
}

void require_same_names(const std::vector<FileSequence>& a, const std::vector<FileSequence>& b,
                        const std::string& what_a, const std::string& what_b) {
  bool same = a.size() == b.size();
  for (std::size_t i = 0; same && i < a.size(); ++i) same = a[i].name == b[i].name;
  if (!same) {
    throw std::runtime_error(what_a + " and " + what_b + " hold different sequences: " + what_a +
                             " " + names_of(a) + ", " + what_b + " " + names_of(b));
  }
}

SequenceFiles pair_up(const FileSequence& predictions, const FileSequence& truths,
                      const FileSequence* flows) {
  SequenceFiles files{predictions.name, predictions.files, truths.files, {}};
  const std::size_t frames = files.predictions.size();
  if (files.ground_truths.size() != frames) {
    throw std::runtime_error("sequence '" + files.name + "': " + std::to_string(frames) +
                             " predictions but " + std::to_string(files.ground_truths.size()) +
                             " ground-truth frames");
  }
  if (flows == nullptr) return files;
  files.flows = flows->files;
  if (files.flows.size() + 1 < frames) {
    throw std::runtime_error("sequence '" + files.name +
                             "': " + std::to_string(files.flows.size()) + " flow files but " +
                             std::to_string(frames) + " frames need " + std::to_string(frames - 1));
  }
  return files;
}

std::string frame_label(const SequenceFiles& files, std::size_t i) {
  return "sequence '" + files.name + "' frame " + std::to_string(i) + ": ";
}

struct Frame {
  cv::Mat prediction, truth, flow;
};

// Frame i of a sequence with its sizes checked; *first_size is set by frame 0.
Frame read_frame(const SequenceFiles& files, std::size_t i, cv::Size* first_size) {
  const std::string& pred_path = files.predictions[i];
  const std::string& truth_path = files.ground_truths.at(i);
  const std::string where = frame_label(files, i);
  Frame frame{read_disparity_file(pred_path), read_disparity_file(truth_path), cv::Mat()};
  if (frame.prediction.size() != frame.truth.size()) {
    throw std::runtime_error(where + "prediction '" + pred_path + "' is " +
                             size_text(frame.prediction) + " but ground truth '" + truth_path +
                             "' is " + size_text(frame.truth));
  }
  if (i == 0) *first_size = frame.truth.size();
  if (frame.truth.size() != *first_size) {
    throw std::runtime_error(where + "ground truth '" + truth_path + "' is " +
                             size_text(frame.truth) + " but frame 0 is " +
                             std::to_string(first_size->width) + "x" +
                             std::to_string(first_size->height));
  }
  if (i + 1 < files.predictions.size() && !files.flows.empty()) {
    frame.flow = read_flo(files.flows[i]);
    if (frame.flow.size() != frame.truth.size()) {
      throw std::runtime_error(where + "flow '" + files.flows[i] + "' is " + size_text(frame.flow) +
                               " but ground truth '" + truth_path + "' is " +
                               size_text(frame.truth));
    }
  }
  return frame;
}

}  // namespace

std::vector<SequenceFiles> match_sequence_files(const std::string& prediction_folder,
                                                const std::string& truth_folder,
                                                const std::string& flow_folder) {
  std::vector<FileSequence> predictions =
      list_file_sequences(prediction_folder, kDisparityExtensions, "prediction");
  std::vector<FileSequence> truths =
      list_file_sequences(truth_folder, kDisparityExtensions, "ground-truth");
  std::vector<FileSequence> flows;
  if (!flow_folder.empty()) flows = list_file_sequences(flow_folder, kFlowExtensions, "flow");
  // Frames given directly form one sequence whatever the folders are called.
  const bool direct =
      predictions.size() == 1 && predictions[0].direct && truths.size() == 1 && truths[0].direct;
  if (direct) {
    truths[0].name = predictions[0].name;
    if (flows.size() == 1 && flows[0].direct) flows[0].name = predictions[0].name;
  }
  require_same_names(predictions, truths, "predictions", "ground truth");
  if (!flows.empty()) require_same_names(predictions, flows, "predictions", "flow");
  std::vector<SequenceFiles> matched;
  for (std::size_t s = 0; s < predictions.size(); ++s) {
    matched.push_back(pair_up(predictions[s], truths[s], flows.empty() ? nullptr : &flows[s]));
  }
  return matched;
}

SequenceMetrics evaluate_sequence_files(const SequenceFiles& files,
                                        const EvaluationOptions& options,
                                        const FrameObserver& observer) {
  SequenceEvaluator evaluator(files.name, options);
  SequenceFiles used = files;
  if (options.protocol == EvalProtocol::kDynamicStereo) used.flows.clear();  // pixel-aligned
  cv::Size first_size;
  for (std::size_t i = 0; i < files.predictions.size(); ++i) {
    const Frame frame = read_frame(used, i, &first_size);
    try {
      evaluator.add(frame.prediction, frame.truth, frame.flow);
    } catch (const std::invalid_argument& error) {
      throw std::runtime_error(frame_label(files, i) + "'" + files.predictions[i] + "' vs '" +
                               files.ground_truths[i] + "': " + error.what());
    }
    if (observer) observer(files, i, frame.prediction, frame.truth);
  }
  return evaluator.result();
}

EvaluationResult evaluate_sequence_files(const std::vector<SequenceFiles>& sequences,
                                         const EvaluationOptions& options,
                                         const FrameObserver& observer) {
  std::vector<SequenceMetrics> metrics;
  for (const SequenceFiles& files : sequences) {
    metrics.push_back(evaluate_sequence_files(files, options, observer));
  }
  return summarize(std::move(metrics), options.protocol, options.depth.has_value());
}

}  // namespace tistsl::stages
