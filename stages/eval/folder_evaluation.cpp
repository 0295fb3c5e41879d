#include "stages/eval/folder_evaluation.h"

#include <filesystem>
#include <map>
#include <stdexcept>

#include "stages/eval/eval_inputs.h"
#include "stages/io/flo.h"
#include "stages/io/size_text.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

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
  SequenceFiles files{predictions.name, predictions.files, truths.files, {}, {}};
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

// The confidence file of every prediction frame: the one in `found` with the frame's file name.
std::vector<std::string> confidences_of(const SequenceFiles& files, const FileSequence& found) {
  std::map<std::string, std::vector<std::string>> by_stem;
  for (const std::string& path : found.files) {
    by_stem[fs::path(path).stem().string()].push_back(path);
  }
  const fs::path folder = fs::path(found.files.front()).parent_path();
  std::vector<std::string> matched;
  for (std::size_t i = 0; i < files.predictions.size(); ++i) {
    const std::string& prediction = files.predictions[i];
    const std::string stem = fs::path(prediction).stem().string();
    const auto it = by_stem.find(stem);
    if (it == by_stem.end()) {
      throw std::runtime_error(frame_label(files, i) + "no confidence file '" +
                               (folder / stem).string() + ".png' or '.pfm' for prediction '" +
                               prediction + "'");
    }
    if (it->second.size() > 1) {
      throw std::runtime_error(frame_label(files, i) + "confidence files '" + it->second[0] +
                               "' and '" + it->second[1] + "' both match prediction '" +
                               prediction + "'");
    }
    matched.push_back(it->second.front());
  }
  return matched;
}

struct Frame {
  cv::Mat prediction, truth, flow, confidence;
};

// Frame i of a sequence with its sizes checked; *first_size is set by frame 0.
Frame read_frame(const SequenceFiles& files, std::size_t i, cv::Size* first_size) {
  const std::string& pred_path = files.predictions[i];
  const std::string& truth_path = files.ground_truths.at(i);
  const std::string where = frame_label(files, i);
  Frame frame{read_disparity_file(pred_path), read_disparity_file(truth_path), cv::Mat(),
              cv::Mat()};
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
  if (!files.confidences.empty()) {
    frame.confidence = read_confidence_file(files.confidences[i]);
    if (frame.confidence.size() != frame.truth.size()) {
      throw std::runtime_error(where + "confidence '" + files.confidences[i] + "' is " +
                               size_text(frame.confidence) + " but ground truth '" + truth_path +
                               "' is " + size_text(frame.truth));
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

void match_confidence_files(const std::string& folder, std::vector<SequenceFiles>* sequences) {
  const std::vector<FileSequence> found =
      list_file_sequences(folder, kConfidenceExtensions, "confidence");
  // Frames given directly belong to the one sequence whatever the folders are called.
  const bool direct = found.size() == 1 && found[0].direct && sequences->size() == 1;
  for (SequenceFiles& files : *sequences) {
    const FileSequence* match = direct ? &found[0] : nullptr;
    for (const FileSequence& s : found) {
      if (!direct && s.name == files.name) match = &s;
    }
    if (match == nullptr) {
      throw std::runtime_error("confidence folder '" + folder + "': no sequence '" + files.name +
                               "'");
    }
    files.confidences = confidences_of(files, *match);
  }
}

SequenceMetrics evaluate_sequence_files(const SequenceFiles& files,
                                        const EvaluationOptions& options,
                                        const FrameObserver& observer) {
  SequenceEvaluator evaluator(files.name, options);
  SequenceFiles used = files;
  if (options.protocol == EvalProtocol::kDynamicStereo) used.flows.clear();  // pixel-aligned
  if (!options.confidence) used.confidences.clear();
  if (used.confidences.size() != (options.confidence ? files.predictions.size() : 0)) {
    throw std::runtime_error("sequence '" + files.name + "': confidence is evaluated but " +
                             std::to_string(used.confidences.size()) + " confidence files for " +
                             std::to_string(files.predictions.size()) + " predictions");
  }
  cv::Size first_size;
  for (std::size_t i = 0; i < files.predictions.size(); ++i) {
    const Frame frame = read_frame(used, i, &first_size);
    try {
      evaluator.add(frame.prediction, frame.truth, frame.flow, frame.confidence);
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
  return summarize(std::move(metrics), options.protocol, options.depth.has_value(),
                   options.confidence.has_value());
}

}  // namespace tistsl::stages
