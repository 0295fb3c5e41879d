// `tistsl bench [pipeline] [INPUT]`: the matcher alone and the whole online pipeline on the same
// frames, side by side: per-stage median and p90 latency, frames per second, peak memory,
// resolution, iterations, precision and threads, as a table or --json. `tistsl bench model`
// (bench_model.h) times the network alone on random inputs.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/stage_registry.h"
#include "tools/cli/matcher_flags.h"

namespace tistsl::tools {

struct BenchOptions {
  std::string
      input;  // video directory; default: ../shared/data/real_video_1280x720, else synthetic
  std::string source = "directory";  // source stage (synthetic when no input is found)
  MatcherFlags network;              // matcher, weights, mode (ip | fvp), iters, precision, device
  int threads = 0;                   // 0 = every core
  std::size_t frames = 3;            // timed frames, from the first
  std::size_t warmup = 2;  // untimed matcher calls first (2: FVP also warms its fused path)
  std::vector<std::string> plugins;   // shared libraries loaded first
  std::vector<std::string> settings;  // KEY=VALUE stage options
  std::string out;    // pipeline outputs; empty = a scratch directory removed afterwards
  bool json = false;  // one JSON object instead of the table
};

// The input used when none is given: the real 1280x720 video beside the repository
// ($TISTSL_SHARED_DIR or ../shared), or "" when absent (then the synthetic source is used).
std::string default_bench_input();

// Adds the options to `bench` itself (`tistsl bench` runs the pipeline benchmark) and the
// `pipeline` subcommand with the same options. Keeps `tistsl bench model` working.
void add_bench_command(CLI::App& bench, pipeline::StageRegistry& registry);

void run_bench(const BenchOptions& options, pipeline::StageRegistry& registry);

}  // namespace tistsl::tools
