#include "tools/cli/bench_model.h"

#include <chrono>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "model/tis_stereo.h"
#include "pipeline/run_report.h"
#include "pipeline/thread_budget.h"
#include "stages/network/network_loading.h"
#include "stages/network/op_profiler.h"
#include "stages/network/precision.h"
#include "tools/cli/matcher_flags.h"

namespace tistsl::tools {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void validate(const BenchModelOptions& o) {
  if (o.height < 32 || o.width < 32 || o.height % 32 || o.width % 32) {
    throw std::invalid_argument("--height and --width must be positive multiples of 32, got " +
                                std::to_string(o.height) + "x" + std::to_string(o.width));
  }
  if (o.reps < 1) throw std::invalid_argument("--reps must be >= 1, got " + std::to_string(o.reps));
}

// GFLOP/s of a GRU-sized 3x3 convolution (384 -> 128 channels at 64x80), the machine's
// reachable convolution throughput for the fraction reported next to the network's.
double reference_conv_gflops(const torch::Device& device, stages::Precision precision) {
  const torch::Tensor x = torch::randn({1, 384, 64, 80}, torch::TensorOptions().device(device));
  torch::nn::Conv2d conv(torch::nn::Conv2dOptions(384, 128, 3).padding(1));
  conv->to(device);
  const double flop = 2.0 * 128 * 64 * 80 * 384 * 9;
  const stages::PrecisionScope scope(precision, device);
  conv->forward(x);
  std::vector<double> times;
  for (int i = 0; i < 5; ++i) {
    const auto start = Clock::now();
    conv->forward(x);
    stages::synchronize(device);
    times.push_back(seconds_since(start));
  }
  return flop / pipeline::nearest_rank(times, 0.5) / 1e9;
}

// The figures as one JSON line or aligned text, then the slowest operators when profiled.
void print_report(const nlohmann::json& out, const std::vector<stages::OpStat>& ops,
                  const std::vector<stages::OpStat>& convolutions,
                  const std::vector<stages::OpStat>& others, const BenchModelOptions& o) {
  if (o.json) {
    std::cout << out.dump() << "\n";
  } else {
    for (const auto& [key, value] : out.items()) {
      std::cout << std::left << std::setw(26) << key << value.dump() << "\n";
    }
  }
  if (o.profile) {
    std::cout << "slowest operators in one pass (inclusive seconds, calls):\n";
    for (size_t i = 0; i < std::min<size_t>(ops.size(), 25); ++i) {
      std::cout << "  " << std::left << std::setw(40) << ops[i].name << std::setw(12)
                << ops[i].seconds << ops[i].calls << "\n";
    }
    std::cout << "slowest convolution shapes (input * weight; seconds, calls, GFLOP/s):\n";
    for (size_t i = 0; i < std::min<size_t>(convolutions.size(), 200); ++i) {
      const stages::OpStat& c = convolutions[i];
      std::ostringstream rate;
      rate << std::fixed << std::setprecision(1) << c.flop / c.seconds / 1e9;
      std::cout << "  " << std::left << std::setw(48) << c.name << std::setw(12) << c.seconds
                << std::setw(6) << c.calls << rate.str() << "\n";
    }
    std::cout << "slowest other operators by input shapes (inclusive seconds, calls):\n";
    for (size_t i = 0; i < std::min<size_t>(others.size(), 60); ++i) {
      std::cout << "  " << std::left << std::setw(72) << others[i].name << std::setw(12)
                << others[i].seconds << others[i].calls << "\n";
    }
  }
}

struct ProfiledPasses {
  double gflop = 0;                               // of one pass (a fused one when streaming)
  std::vector<stages::OpStat> ops, convolutions, others;  // with --profile
};

// The passes before the timed ones: the warm-up counts the arithmetic (when streaming, a second
// pass counts a fused frame, since the first skips fusion); with --profile a warm pass lists the
// operators, and one more the convolution shapes (recording shapes costs a little per operator).
template <typename Run>
ProfiledPasses profile_passes(Run& run_once, bool stream, bool profile) {
  ProfiledPasses passes;
  {
    stages::OpProfiler profiler(/*count_flop=*/true);
    run_once();
    if (stream) {
      profiler.reset();
      run_once();
    }
    passes.gflop = profiler.flop() / 1e9;
  }
  if (profile) {
    {
      stages::OpProfiler profiler(/*count_flop=*/false);
      run_once();
      passes.ops = profiler.stats();
    }
    stages::OpProfiler profiler(/*count_flop=*/true, /*other_shapes=*/true);
    run_once();
    passes.convolutions = profiler.convolution_stats();
    passes.others = profiler.other_stats();
  }
  return passes;
}

}  // namespace

void run_bench_model(const BenchModelOptions& o) {
  validate(o);
  pipeline::ThreadBudget budget(o.threads);
  const torch::Device device = stages::torch_device(o.device);
  const stages::Precision precision = stages::resolve_precision(o.precision, device);
  torch::manual_seed(0);
  model::TisStereo network(model::TisOptions::preset(o.preset));
  network->to(device);
  network->eval();
  network->set_channels_last(!o.nchw);  // as tistsl infer runs it, unless asked
  c10::InferenceMode inference;
  const auto image = [&] { return torch::rand({1, 3, o.height, o.width}, device) * 255; };
  const torch::Tensor left = image(), right = image();
  const bool stream = o.mode == stages::InferenceMode::kForward;
  model::TemporalState state;
  // As the network matcher runs each mode: IP keeps no temporal state (recording it held every
  // iteration's hidden states, 660 MB at 1024x1280 for the official preset in float32).
  const auto run_once = [&] {
    const stages::PrecisionScope scope(precision, device);
    if (stream) {
      state = network->forward_frame(left, right, std::move(state), o.iters).state;
    } else {
      network->forward(left, right, o.iters);
    }
    stages::synchronize(device);
  };
  const ProfiledPasses passes = profile_passes(run_once, stream, o.profile);
  std::vector<double> times;
  for (int r = 0; r < o.reps; ++r) {
    const auto start = Clock::now();
    run_once();
    times.push_back(seconds_since(start));
  }
  const double median_s = pipeline::nearest_rank(times, 0.5);
  const double reference = reference_conv_gflops(device, precision);
  nlohmann::json out = {{"height", o.height},
                        {"width", o.width},
                        {"iters", o.iters},
                        {"mode", stages::inference_mode_name(o.mode)},
                        {"precision", stages::precision_name(precision)},
                        {"preset", o.preset},
                        {"layout", o.nchw ? "nchw" : "channels_last"},
                        {"device", stages::device_choice_name(o.device)},
                        {"threads", budget.threads()},
                        {"reps", o.reps},
                        {"median_s", median_s},
                        {"times_s", times},
                        {"peak_rss_mb", pipeline::peak_rss_mb()},
                        {"gflop", passes.gflop},
                        {"network_gflops", passes.gflop / median_s},
                        {"reference_conv_gflops", reference},
                        {"conv_throughput_fraction", passes.gflop / median_s / reference}};
  print_report(out, passes.ops, passes.convolutions, passes.others, o);
}

void add_bench_model_command(CLI::App& bench) {
  auto o = std::make_shared<BenchModelOptions>();
  CLI::App* command = bench.add_subcommand("model", "time the network alone on random inputs");
  command->add_option("--height", o->height, "input height (multiple of 32)")
      ->capture_default_str();
  command->add_option("--width", o->width, "input width (multiple of 32)")->capture_default_str();
  add_iters_option(command, o->iters, std::to_string(o->iters));
  add_mode_option(command, o->mode,
                  {stages::InferenceMode::kImage, stages::InferenceMode::kForward},
                  " (fvp: a stream)");
  add_precision_option(command, o->precision);
  command->add_option("--preset", o->preset, "official | small")->capture_default_str();
  add_device_option(command, o->device);
  command->add_option("--threads", o->threads, "threads (0 = all cores)")->capture_default_str();
  command->add_option("--reps", o->reps, "timed passes after one warm-up")->capture_default_str();
  command->add_flag("--json", o->json, "print one JSON object");
  command->add_flag("--profile", o->profile, "also list the slowest operators");
  command->add_flag(
      "--nchw", o->nchw,
      "run the 2D layers in NCHW layout instead of channels-last (the layout before)");
  command->callback([o] { run_bench_model(*o); });
}

}  // namespace tistsl::tools
