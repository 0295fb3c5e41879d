#include "tools/protocol/protocol_data.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include "stages/datasets/hamlyn.h"
#include "stages/datasets/scared.h"
#include "stages/eval/folder_evaluation.h"
#include "stages/io/flo.h"
#include "stages/io/pfm.h"
#include "tools/protocol/synthetic_data.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

// N of a folder named dataset_N, or 0.
int subject_number(const fs::path& dir) {
  const std::string name = dir.filename().string();
  const std::string prefix = "dataset_";
  if (name.size() <= prefix.size() || name.rfind(prefix, 0) != 0) return 0;
  const std::string digits = name.substr(prefix.size());
  if (!std::all_of(digits.begin(), digits.end(), ::isdigit) || digits.size() > 6) return 0;
  return std::stoi(digits);
}

std::string subjects_text(const std::vector<int>& subjects) {
  std::string text;
  for (int s : subjects) text += (text.empty() ? "" : ",") + std::to_string(s);
  return text;
}

bool excluded(const ProtocolConfig& config, const stages::StereoSequence& sequence) {
  const auto& names = config.exclude_sequences;
  if (std::find(names.begin(), names.end(), sequence.name()) != names.end()) return true;
  const cv::Size size = sequence.image_size();
  for (const std::vector<int>& hw : config.exclude_sizes) {
    if (hw[0] == size.height && hw[1] == size.width) return true;
  }
  return false;
}

stages::EvaluationOptions evaluation_options(const ProtocolConfig& config,
                                             const stages::StereoSequence& sequence) {
  stages::EvaluationOptions options;
  options.protocol = stages::parse_eval_protocol(config.eval_protocol);
  const auto geometry = sequence.geometry();
  if (config.depth && geometry && geometry->focal_px > 0 && geometry->baseline > 0) {
    options.depth = stages::DepthOptions{geometry->focal_px, geometry->baseline};
  }
  return options;
}

stages::Dataset open_test_dataset(const ProtocolConfig& config, const ProtocolFold& fold) {
  if (config.protocol == "synthetic") return open_synthetic_test_data(config);
  if (config.protocol == "scared") {
    stages::ScaredOptions options;
    options.video = true;
    options.max_video_frames = config.test_frames;
    options.video_ground_truth = true;
    return stages::open_scared(fold.test_root, options);
  }
  stages::HamlynOptions options;
  options.baseline_mm = config.hamlyn_baseline_mm;
  options.max_frames = config.test_frames;
  return stages::open_hamlyn(fold.test_root, options);
}

// RUN_DIR/FOLDER/NAME, which must exist.
std::string existing_file(const std::string& run_dir, const char* folder, const std::string& name) {
  const fs::path path = fs::path(run_dir) / folder / name;
  if (!fs::is_regular_file(path)) {
    const std::string what = std::string(folder) == "disparity" ? "prediction" : "confidence";
    throw std::runtime_error(what + " '" + path.string() + "': missing");
  }
  return path.string();
}

}  // namespace

std::string slug(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  }
  return out.empty() ? "_" : out;
}

std::map<int, std::string> scared_subject_folders(const std::string& root,
                                                  const std::vector<int>& subjects) {
  const std::string where = "SCARED root '" + root + "': ";
  if (!fs::is_directory(root)) throw std::runtime_error(where + "is not a folder");
  std::map<int, std::string> found;
  if (subject_number(root) > 0) found[subject_number(root)] = root;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    if (it.depth() >= 3 || !it->is_directory()) {
      if (it.depth() >= 3) it.disable_recursion_pending();
      continue;
    }
    const int number = subject_number(it->path());
    if (number > 0 && !found.count(number)) found[number] = it->path().string();
  }
  std::map<int, std::string> selected;
  for (int subject : subjects) {
    if (!found.count(subject)) {
      throw std::runtime_error(where + "has no dataset_" + std::to_string(subject) +
                               " folder (subjects " + subjects_text(subjects) + " are needed)");
    }
    selected[subject] = found[subject];
  }
  return selected;
}

std::vector<ProtocolFold> plan_folds(const ProtocolConfig& config) {
  if (config.protocol == "synthetic") return synthetic_folds(config);
  std::vector<ProtocolFold> folds;
  if (config.protocol == "hamlyn") {
    if (config.root.empty())
      throw std::runtime_error("protocol hamlyn: --root (Hamlyn) is required");
    if (config.train_root.empty()) {
      throw std::runtime_error("protocol hamlyn: --train-root (the SCARED release) is required");
    }
    ProtocolFold fold{"all", {}, config.root, std::nullopt};
    for (const auto& [subject, dir] : scared_subject_folders(config.train_root, config.subjects)) {
      fold.train_roots.push_back(dir);
    }
    folds.push_back(fold);
    return folds;
  }
  if (config.root.empty()) throw std::runtime_error("protocol scared: --root is required");
  const std::map<int, std::string> dirs = scared_subject_folders(config.root, config.subjects);
  for (int held_out : config.subjects) {
    if (!config.folds.empty() &&
        std::find(config.folds.begin(), config.folds.end(), held_out) == config.folds.end()) {
      continue;
    }
    ProtocolFold fold{"subject_" + std::to_string(held_out), {}, dirs.at(held_out), std::nullopt};
    for (int subject : config.subjects) {
      if (subject != held_out) fold.train_roots.push_back(dirs.at(subject));
    }
    folds.push_back(fold);
  }
  return folds;
}

TestSet open_test_set(const ProtocolConfig& config, const ProtocolFold& fold) {
  TestSet set;
  set.dataset = open_test_dataset(config, fold);
  for (std::size_t i = 0; i < set.dataset.sequences.size(); ++i) {
    const stages::StereoSequence& sequence = *set.dataset.sequences[i].sequence;
    const std::string& name = sequence.name();
    const bool video = name.size() > 6 && name.compare(name.size() - 6, 6, "/video") == 0;
    if (config.protocol == "scared" && !video) continue;
    if (config.protocol == "hamlyn" && excluded(config, sequence)) continue;
    TestSequence test;
    test.index = i;
    test.name = name;
    test.slug = slug(name);
    test.evaluation = evaluation_options(config, sequence);
    set.sequences.push_back(std::move(test));
  }
  if (set.sequences.empty()) {
    throw std::runtime_error("test data '" + fold.test_root + "' of fold " + fold.name +
                             ": no test sequence (SCARED: keyframe videos data/rgb.mp4; Hamlyn: "
                             "rectifiedXX folders not excluded by the config)");
  }
  return set;
}

void write_ground_truth(TestSet& set, const std::string& folder, std::ostream& log) {
  for (TestSequence& test : set.sequences) {
    stages::StereoSequence& sequence = *set.dataset.sequences[test.index].sequence;
    const fs::path dir = fs::path(folder) / test.slug;
    fs::create_directories(dir);
    test.frames.clear();
    test.ground_truths.clear();
    test.flows.clear();
    std::size_t labelled = 0, with_flow = 0;
    for (std::size_t i = 0; i < sequence.size(); ++i) {
      const stages::StereoFrame frame = sequence.read(i);
      const std::string path = (dir / (frame.name + ".pfm")).string();
      const bool known = !frame.disparity.empty();
      labelled += known ? 1 : 0;
      stages::write_pfm(path, known ? frame.disparity : cv::Mat::zeros(frame.left.size(), CV_32F));
      test.frames.push_back(frame.name);
      test.ground_truths.push_back(path);
      if (frame.flow.empty()) continue;
      fs::create_directories(dir / "flow");
      test.flows.push_back((dir / "flow" / (frame.name + ".flo")).string());
      stages::write_flo(test.flows.back(), frame.flow);
      ++with_flow;
    }
    // TEPE follows the flow only when every pair has it; otherwise it compares pixels in place.
    if (with_flow + 1 < sequence.size()) test.flows.clear();
    log << "  test " << test.name << ": " << sequence.size() << " frames, " << labelled
        << " with ground truth" << (test.flows.empty() ? "" : " and flow")
        << (test.evaluation.depth ? ", depth MAE" : "") << "\n";
  }
}

stages::EvaluationResult evaluate_runs(const ProtocolConfig& config, const TestSet& set,
                                       const std::vector<std::string>& run_dirs, bool confidence) {
  std::vector<stages::SequenceMetrics> metrics;
  bool has_depth = false;
  for (std::size_t s = 0; s < set.sequences.size(); ++s) {
    const TestSequence& test = set.sequences[s];
    stages::SequenceFiles files;
    files.name = test.name;
    files.ground_truths = test.ground_truths;
    files.flows = test.flows;
    stages::EvaluationOptions options = test.evaluation;
    for (const std::string& frame : test.frames) {
      files.predictions.push_back(existing_file(run_dirs.at(s), "disparity", frame + ".pfm"));
      if (confidence) {
        files.confidences.push_back(existing_file(run_dirs.at(s), "confidence", frame + ".png"));
      }
    }
    if (confidence) {
      // The same valid pixels as EPE, and Table III's error threshold of 1 px.
      stages::ConfidenceOptions c;
      c.min_disparity = options.codd.min_disparity;
      c.max_disparity = options.codd.max_disparity;
      options.confidence = c;
    }
    has_depth = has_depth || options.depth.has_value();
    metrics.push_back(stages::evaluate_sequence_files(files, options));
  }
  return stages::summarize(std::move(metrics), stages::parse_eval_protocol(config.eval_protocol),
                           has_depth, confidence);
}

}  // namespace tistsl::tools
