#include "tools/cli/predict_command.h"

#include <torch/torch.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "pipeline/thread_budget.h"
#include "stages/io/disparity_color.h"
#include "stages/io/image_file.h"
#include "stages/io/pfm.h"
#include "stages/matchers/network_matcher.h"

namespace tistsl::tools {

namespace {

void ensure_parent_directory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

void validate(const PredictOptions& options) {
  if (options.out.empty()) throw std::invalid_argument("--out is required");
}

}  // namespace

void run_predict(const PredictOptions& given) {
  validate(given);
  PredictOptions options = given;
  options.network = resolve_matcher_flags(given.network);
  pipeline::ThreadBudget budget(options.threads);
  torch::manual_seed(0);  // random-weight smoke runs are reproducible
  const std::unique_ptr<stages::MatcherStage> matcher = stages::create_network_matcher(
      stages::network_matcher_options_from(matcher_stage_options(options.network)));
  stages::StereoFrame pair;
  pair.name = options.left;
  pair.left = stages::read_bgr_image(options.left);
  pair.right = stages::read_bgr_image(options.right);
  const auto start = std::chrono::steady_clock::now();
  const cv::Mat disparity = matcher->process(pair);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ensure_parent_directory(options.out);
  stages::write_pfm(options.out, disparity);
  if (!options.png.empty()) {
    const auto [low, high] = stages::disparity_range(disparity);
    ensure_parent_directory(options.png);
    stages::write_png_atomic(options.png, stages::colorize_disparity(disparity, low, high));
  }
  std::cout << "disparity " << disparity.cols << "x" << disparity.rows << " written to "
            << options.out << " (" << options.network.iters << " iterations, " << seconds << " s, "
            << budget.threads() << " threads, "
            << stages::precision_choice_name(options.network.precision) << "; "
            << matcher->summary() << ")\n";
}

void add_predict_command(CLI::App& app) {
  auto options = std::make_shared<PredictOptions>();
  CLI::App* command = app.add_subcommand("predict", "disparity of one rectified stereo pair");
  add_matcher_flags(command, options->network,
                    {false,
                     {stages::InferenceMode::kImage},
                     " (one pair; the video modes need a sequence: tistsl infer)"});
  command->add_option("--left", options->left, "left image")->required();
  command->add_option("--right", options->right, "right image")->required();
  command->add_option("--out", options->out, "output disparity (PFM, pixels)")->required();
  command->add_option("--png", options->png, "optional colourised disparity PNG");
  command->add_option("--threads", options->threads, "threads (0 = all cores)")
      ->capture_default_str();
  command->callback([options] { run_predict(*options); });
}

}  // namespace tistsl::tools
