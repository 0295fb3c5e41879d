#include "tools/cli/predict_command.h"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "pipeline/thread_budget.h"
#include "stages/io/disparity_color.h"
#include "stages/io/pfm.h"
#include "stages/matchers/network_matcher.h"
#include "stages/network/image_tensor.h"
#include "stages/network/network_loading.h"
#include "stages/network/precision.h"

namespace tistsl::tools {

namespace {

void ensure_parent_directory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

void validate(const PredictOptions& options) {
  if (options.mode != "ip") {
    throw std::invalid_argument("--mode must be ip for one pair (got '" + options.mode +
                                "'); video modes need a sequence");
  }
  if (options.out.empty()) throw std::invalid_argument("--out is required");
}

}  // namespace

void run_predict(const PredictOptions& options) {
  validate(options);
  pipeline::ThreadBudget budget(options.threads);
  torch::manual_seed(0);  // random-weight smoke runs are reproducible
  stages::NetworkMatcherOptions network;
  network.weights = options.weights;
  network.random_weights = options.random_weights;
  network.preset = options.preset;
  network.iters = options.iters;
  network.device = options.device;
  network.precision = options.precision;
  network.temporal = false;
  const std::unique_ptr<stages::MatcherStage> matcher = stages::create_network_matcher(network);
  stages::StereoFrame pair;
  pair.name = options.left;
  pair.left = stages::read_image(options.left);
  pair.right = stages::read_image(options.right);
  if (pair.left.size() != pair.right.size()) {
    throw std::invalid_argument("'" + options.left + "' and '" + options.right +
                                "' differ in size: " + std::to_string(pair.left.cols) + "x" +
                                std::to_string(pair.left.rows) + " vs " +
                                std::to_string(pair.right.cols) + "x" +
                                std::to_string(pair.right.rows));
  }
  const auto start = std::chrono::steady_clock::now();
  const cv::Mat disparity = matcher->process(pair);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string precision = stages::precision_name(
      stages::parse_precision(network.precision, stages::parse_device(network.device)));
  ensure_parent_directory(options.out);
  stages::write_pfm(options.out, disparity);
  if (!options.png.empty()) {
    const auto [low, high] = stages::disparity_range(disparity);
    ensure_parent_directory(options.png);
    stages::write_png_atomic(options.png, stages::colorize_disparity(disparity, low, high));
  }
  std::cout << "disparity " << disparity.cols << "x" << disparity.rows << " written to "
            << options.out << " (" << options.iters << " iterations, " << seconds << " s, "
            << budget.threads() << " threads, " << precision << "; " << matcher->summary() << ")\n";
}

void add_predict_command(CLI::App& app) {
  auto options = std::make_shared<PredictOptions>();
  CLI::App* command = app.add_subcommand("predict", "disparity of one rectified stereo pair");
  auto* weights = command->add_option("--weights", options->weights, "safetensors checkpoint")
                      ->check(CLI::ExistingFile);
  command
      ->add_flag("--random-weights", options->random_weights,
                 "smoke run with seeded random weights (meaningless output)")
      ->excludes(weights);
  command->add_option("--preset", options->preset,
                      "architecture (official|small); default: read from the weights");
  command->add_option("--left", options->left, "left image")->required();
  command->add_option("--right", options->right, "right image")->required();
  command->add_option("--iters", options->iters, "GRU iterations")->capture_default_str();
  command->add_option("--mode", options->mode, "prediction mode (ip)")->capture_default_str();
  command->add_option("--out", options->out, "output disparity (PFM, pixels)")->required();
  command->add_option("--png", options->png, "optional colourised disparity PNG");
  command->add_option("--device", options->device, "cpu | cuda | cuda:N")->capture_default_str();
  command
      ->add_option("--precision", options->precision,
                   "fp32 | bf16 | auto (bf16 where the device has it natively)")
      ->capture_default_str();
  command->add_option("--threads", options->threads, "threads (0 = all cores)")
      ->capture_default_str();
  command->callback([options] { run_predict(*options); });
}

}  // namespace tistsl::tools
