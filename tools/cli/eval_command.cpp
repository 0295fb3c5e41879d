#include "tools/cli/eval_command.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <stdexcept>

#include "stages/eval/comparison.h"
#include "stages/eval/eval_inputs.h"
#include "stages/eval/folder_evaluation.h"
#include "stages/eval/report.h"
#include "stages/eval/results_text.h"
#include "stages/eval/sequence_pictures.h"
#include "stages/geometry/calibration.h"
#include "stages/geometry/depth.h"
#include "stages/geometry/rectification.h"

namespace tistsl::tools {

namespace {

using stages::EvaluationResult;
using stages::SequenceFiles;

void validate(const EvalOptions& options) {
  stages::parse_eval_protocol(options.protocol);  // throws with the accepted names
  if (options.compare_over != "frames" && options.compare_over != "sequences") {
    throw std::invalid_argument("--compare-over must be frames or sequences, got '" +
                                options.compare_over + "'");
  }
  if (options.profile_row < -1 || options.profile_column < -1) {
    throw std::invalid_argument("--profile-row and --profile-col must be >= 0");
  }
}

std::string lower_extension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

// f and B of the rectified frames the predictions were made on.
stages::StereoGeometry calibration_geometry(const std::string& path, cv::Size frame_size) {
  if (lower_extension(path) == ".json") return stages::read_scared_reprojection(path);
  const stages::StereoCalibration calibration = stages::read_calibration(path);
  if (stages::is_rectified(calibration)) return stages::rectified_geometry(calibration);
  return stages::Rectifier(calibration, frame_size).geometry();
}

stages::EvaluationOptions evaluation_options(const EvalOptions& options,
                                             const std::vector<SequenceFiles>& sequences) {
  stages::EvaluationOptions evaluation;
  evaluation.protocol = stages::parse_eval_protocol(options.protocol);
  if (!options.calibration.empty()) {
    const cv::Size size =
        stages::read_disparity_file(sequences.front().ground_truths.front()).size();
    const stages::StereoGeometry geometry = calibration_geometry(options.calibration, size);
    evaluation.depth = stages::DepthOptions{geometry.focal_px, geometry.baseline};
  }
  if (!options.confidence.empty()) {
    // The pixels the protocol's EPE counts (DynamicStereo: 0 < g < 512), errors above 1 px.
    stages::ConfidenceOptions confidence;
    if (evaluation.protocol == stages::EvalProtocol::kDynamicStereo) {
      confidence.min_disparity = 0.0f;
      confidence.max_disparity = evaluation.dynamic_stereo.max_disparity;
    } else {
      confidence.min_disparity = evaluation.codd.min_disparity;
      confidence.max_disparity = evaluation.codd.max_disparity;
    }
    evaluation.confidence = confidence;
  }
  return evaluation;
}

// Left image files per sequence name, matched like the disparity folders.
std::map<std::string, std::vector<std::string>> left_images(
    const std::string& folder, const std::vector<SequenceFiles>& sequences) {
  const std::vector<stages::FileSequence> found =
      stages::list_file_sequences(folder, stages::kImageExtensions, "left");
  std::map<std::string, std::vector<std::string>> by_name;
  if (found.size() == 1 && found[0].direct && sequences.size() == 1) {
    by_name[sequences[0].name] = found[0].files;
  } else {
    for (const stages::FileSequence& s : found) by_name[s.name] = s.files;
  }
  for (const SequenceFiles& s : sequences) {
    const auto it = by_name.find(s.name);
    if (it == by_name.end()) {
      throw std::runtime_error("left folder '" + folder + "': no sequence '" + s.name + "'");
    }
    if (it->second.size() != s.predictions.size()) {
      throw std::runtime_error("sequence '" + s.name + "': " + std::to_string(it->second.size()) +
                               " left images but " + std::to_string(s.predictions.size()) +
                               " predictions");
    }
  }
  return by_name;
}

cv::Mat read_left(const std::string& path) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) throw std::runtime_error("left image '" + path + "': cannot be read");
  return image;
}

// A second pass over one sequence for the report: profiles and error maps of every method.
stages::ReportSection sequence_section(const EvalOptions& options,
                                       const std::vector<const SequenceFiles*>& methods,
                                       const std::vector<std::string>& names,
                                       const std::vector<std::string>* left,
                                       const std::vector<const stages::SequenceMetrics*>& metrics) {
  const SequenceFiles& files = *methods.front();
  stages::SequencePictureOptions picture_options;
  if (options.profile_column >= 0) {
    picture_options.line = {stages::ProfileAxis::kColumn, options.profile_column};
  } else {
    picture_options.line = {stages::ProfileAxis::kRow, options.profile_row};
  }
  stages::SequencePictures pictures(files.name, names, files.predictions.size(), picture_options);
  for (std::size_t i = 0; i < files.predictions.size(); ++i) {
    std::vector<cv::Mat> predictions;
    for (const SequenceFiles* method : methods) {
      predictions.push_back(stages::read_disparity_file(method->predictions[i]));
    }
    const cv::Mat truth = stages::read_disparity_file(files.ground_truths[i]);
    try {
      pictures.add_frame(left ? read_left((*left)[i]) : cv::Mat(), predictions, truth);
    } catch (const std::invalid_argument& error) {
      throw std::runtime_error("report, sequence '" + files.name + "' frame " + std::to_string(i) +
                               ": " + error.what());
    }
  }
  return pictures.section(metrics);
}

std::string command_line(const EvalOptions& o) {
  std::string line = "tistsl eval --pred " + o.pred + " --gt " + o.gt;
  using Flag = std::pair<const char*, const std::string*>;
  const Flag optional[] = {{"--flow", &o.flow},
                           {"--left", &o.left},
                           {"--calibration", &o.calibration},
                           {"--confidence", &o.confidence},
                           {"--compare", &o.compare},
                           {"--json", &o.json},
                           {"--csv", &o.csv},
                           {"--report", &o.report}};
  if (o.protocol != "codd") line += " --protocol " + o.protocol;
  for (const auto& [flag, value] : optional) {
    if (!value->empty()) line += std::string(" ") + flag + " " + *value;
  }
  return line;
}

struct Evaluated {
  std::vector<SequenceFiles> files;
  EvaluationResult result;
};

using LeftImages = std::map<std::string, std::vector<std::string>>;

// The report page as HTML: a second pass over every sequence for its pictures.
std::string report_html(const EvalOptions& options, const LeftImages& left, const Evaluated& main,
                        const Evaluated* other, const stages::MethodComparison* comparison) {
  stages::ReportPage page;
  page.command = command_line(options);
  page.methods.push_back({options.name, &main.result});
  if (other) page.methods.push_back({options.compare_name, &other->result});
  page.comparison = comparison;
  std::vector<std::string> names = {options.name};
  if (other) names.push_back(options.compare_name);
  for (std::size_t s = 0; s < main.files.size(); ++s) {
    std::vector<const SequenceFiles*> methods = {&main.files[s]};
    std::vector<const stages::SequenceMetrics*> metrics = {&main.result.sequences[s]};
    if (other) {
      methods.push_back(&other->files[s]);
      metrics.push_back(&other->result.sequences[s]);
    }
    const auto it = left.find(main.files[s].name);
    page.sections.push_back(sequence_section(options, methods, names,
                                             it == left.end() ? nullptr : &it->second, metrics));
  }
  return stages::render_report_html(page);
}

// Every output is made in memory first, so a failure leaves none of them half done.
void write_outputs(const EvalOptions& options, const LeftImages& left, const Evaluated& main,
                   const Evaluated* other, const stages::MethodComparison* comparison) {
  std::string json_text, html;
  if (!options.json.empty()) {
    nlohmann::json json = nlohmann::json::parse(stages::metrics_json(main.result, comparison));
    if (other) json["compare_result"] = nlohmann::json::parse(stages::metrics_json(other->result));
    json_text = json.dump(1) + "\n";
  }
  if (!options.report.empty()) html = report_html(options, left, main, other, comparison);
  if (!options.json.empty()) stages::write_text_file(options.json, "JSON", json_text);
  if (!options.csv.empty()) {
    stages::write_text_file(options.csv, "CSV", stages::metrics_csv(main.result));
  }
  if (!options.report.empty()) stages::write_text_file(options.report, "HTML", html);
}

}  // namespace

void run_eval(const EvalOptions& options) {
  validate(options);
  Evaluated main;
  main.files = stages::match_sequence_files(options.pred, options.gt, options.flow);
  if (!options.confidence.empty()) stages::match_confidence_files(options.confidence, &main.files);
  // Inputs are all checked before anything is computed or written.
  LeftImages left;
  if (!options.left.empty()) left = left_images(options.left, main.files);
  const stages::EvaluationOptions evaluation = evaluation_options(options, main.files);
  main.result = stages::evaluate_sequence_files(main.files, evaluation);
  std::optional<Evaluated> other;
  std::optional<stages::MethodComparison> comparison;
  if (!options.compare.empty()) {
    other.emplace();
    other->files = stages::match_sequence_files(options.compare, options.gt, options.flow);
    // One sequence given as frames directly is named after its folder: use --pred's name.
    if (other->files.size() == 1 && main.files.size() == 1) {
      other->files[0].name = main.files[0].name;
    }
    stages::EvaluationOptions other_evaluation = evaluation;
    other_evaluation.confidence.reset();  // --confidence belongs to --pred
    other->result = stages::evaluate_sequence_files(other->files, other_evaluation);
    comparison = stages::compare_methods(
        main.result, other->result, options.name, options.compare_name,
        options.compare_over == "frames" ? stages::ComparisonUnit::kFrames
                                         : stages::ComparisonUnit::kSequences);
  }
  std::cout << options.name << " (protocol " << options.protocol << ")\n"
            << stages::metrics_table(main.result);
  if (other) {
    std::cout << options.compare_name << "\n"
              << stages::metrics_table(other->result, comparison ? &*comparison : nullptr);
  }
  write_outputs(options, left, main, other ? &*other : nullptr,
                comparison ? &*comparison : nullptr);
  for (const std::string* path : {&options.json, &options.csv, &options.report}) {
    if (!path->empty()) std::cout << "wrote " << *path << "\n";
  }
}

void add_eval_command(CLI::App& app) {
  auto options = std::make_shared<EvalOptions>();
  CLI::App* command = app.add_subcommand(
      "eval", "metrics of disparity sequences against ground truth (CODD / DynamicStereo)");
  command->add_option("--pred", options->pred, "predicted disparity folder")->required();
  command->add_option("--gt", options->gt, "ground-truth disparity folder")->required();
  command->add_option("--flow", options->flow, "forward flow folder (.flo, file N = N -> N+1)");
  command->add_option("--protocol", options->protocol, "codd | dynamicstereo")
      ->capture_default_str();
  command->add_option("--json", options->json, "metrics JSON file");
  command->add_option("--csv", options->csv, "metrics CSV file");
  command->add_option("--report", options->report, "self-contained report.html");
  command->add_option("--calibration", options->calibration,
                      "SCARED reprojection JSON or calibration YAML: adds depth MAE (mm)");
  command->add_option("--left", options->left, "left image folder for the profile pictures");
  command->add_option("--compare", options->compare,
                      "second prediction folder: paired t-test and Wilcoxon against --pred");
  command->add_option("--confidence", options->confidence,
                      "confidence folder of --pred (PNG8/PNG16/PFM, W in [0,1]): adds AUROC");
  command->add_option("--name", options->name, "name of --pred")->capture_default_str();
  command->add_option("--compare-name", options->compare_name, "name of --compare")
      ->capture_default_str();
  command->add_option("--compare-over", options->compare_over, "paired over frames | sequences")
      ->capture_default_str();
  auto* row = command->add_option("--profile-row", options->profile_row,
                                  "image row of the temporal profiles (default: middle)");
  command
      ->add_option("--profile-col", options->profile_column,
                   "image column of the temporal profiles instead of a row")
      ->excludes(row);
  command->callback([options] { run_eval(*options); });
}

}  // namespace tistsl::tools
