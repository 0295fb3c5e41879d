// `tistsl predict`: the network on one rectified stereo pair, written as PFM (and a colour PNG).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "tools/cli/matcher_flags.h"

namespace tistsl::tools {

struct PredictOptions {
  // The network only, in IP, at fp32 by default: parity with the official code is checked
  // through predict. No --weights: the embedded checkpoint.
  MatcherFlags network = [] {
    MatcherFlags f;
    f.matcher = stages::network_matcher();
    f.mode = stages::InferenceMode::kImage;
    f.precision = stages::Precision::kFloat32;
    return f;
  }();
  std::string left;   // left image path
  std::string right;  // right image path
  std::string out;    // PFM path of the left disparity, pixels
  std::string png;    // optional colourised disparity
  int threads = 0;    // 0 = every core
};

// Registers the subcommand on `app`; its callback runs run_predict.
void add_predict_command(CLI::App& app);

// Throws std::exception with one line naming the input and the rule on any failure; leaves no
// partial output file under its final name.
void run_predict(const PredictOptions& options);

}  // namespace tistsl::tools
