// `tistsl predict`: the network on one rectified stereo pair, written as PFM (and a colour PNG).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace tistsl::tools {

struct PredictOptions {
  std::string weights;          // safetensors checkpoint
  bool random_weights = false;  // smoke run without a checkpoint
  std::string preset;           // architecture override; default: inferred from the weights
  std::string left;             // left image path
  std::string right;            // right image path
  int64_t iters = 12;           // GRU iterations
  std::string mode = "ip";      // one pair: image prediction only
  std::string out;              // PFM path of the left disparity, pixels
  std::string png;              // optional colourised disparity
  std::string device = "cpu";
  std::string precision = "fp32";  // fp32 | bf16 | auto; fp32 keeps parity with the official code
  int threads = 0;                 // 0 = every core
};

// Registers the subcommand on `app`; its callback runs run_predict.
void add_predict_command(CLI::App& app);

// Throws std::exception with one line naming the input and the rule on any failure; leaves no
// partial output file under its final name.
void run_predict(const PredictOptions& options);

}  // namespace tistsl::tools
