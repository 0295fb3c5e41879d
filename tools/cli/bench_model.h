// `tistsl bench model`: times the network alone on random inputs.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "stages/matchers/inference_mode.h"
#include "stages/network/device_choice.h"
#include "stages/network/precision_choice.h"

namespace tistsl::tools {

struct BenchModelOptions {
  int64_t height = 256;  // pixels, a multiple of 32
  int64_t width = 320;   // pixels, a multiple of 32
  int64_t iters = 12;    // GRU iterations (inference: last one upsampled)
  // ip: independent pairs; fvp: a stream, each frame fusing the last
  stages::InferenceMode mode = stages::InferenceMode::kImage;
  stages::PrecisionChoice precision = stages::Precision::kFloat32;  // nullopt = auto
  std::string preset = "official";
  stages::DeviceChoice device;
  int threads = 2;
  int reps = 5;          // timed forward passes after one warm-up
  bool json = false;     // one JSON object instead of a table
  bool profile = false;  // also print the slowest operators
  bool nchw = false;     // the 2D layers in NCHW instead of channels-last (for comparison)
};

// Adds `model` under the `bench` subcommand.
void add_bench_model_command(CLI::App& bench);

void run_bench_model(const BenchModelOptions& options);

}  // namespace tistsl::tools
