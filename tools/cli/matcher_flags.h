// The matcher flags that `infer`, `bench` and `predict` share, declared once, and the one rule
// that fills their automatic values.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "stages/matchers/inference_mode.h"
#include "stages/matchers/matcher_choice.h"
#include "stages/network/device_choice.h"
#include "stages/network/precision_choice.h"
#include "stages/stage.h"

namespace tistsl::tools {

struct MatcherFlags {
  // auto (resolved: tis with weights, else sgbm) | tis | sgbm | a plugin's matcher
  stages::MatcherChoice matcher;
  std::string weights;          // safetensors checkpoint; none: the embedded one (tis, auto)
  bool random_weights = false;  // tis with seeded random weights (smoke runs)
  std::string preset;           // tis architecture; default: read from the weights
  stages::InferenceMode mode = stages::InferenceMode::kForward;  // as the command allows
  int64_t iters = 0;                  // GRU iterations; 0 = default_iters(mode)
  stages::PrecisionChoice precision;  // nullopt = auto; resolved: fp32 or bf16
  stages::DeviceChoice device;        // cpu | cuda | cuda:N
  // TisOptions::temporal_filter / temporal_filter_px for this run; -1 = the weights' own.
  double temporal_filter = -1;
  double temporal_filter_px = -1;

  // Filled by resolve_matcher_flags, for the run header and run.json.
  bool embedded_weights = false;  // weights is the embedded checkpoint, chosen for the user
  std::string precision_reason;   // "requested" or why auto chose what it chose
};

// What a command offers: `predict` runs the network only, so it has no --matcher.
struct MatcherFlagChoices {
  bool matcher = true;
  std::vector<stages::InferenceMode> modes = stages::all_inference_modes();
  std::string modes_reason;  // why the others are not offered, said with the rule
};

// Declares --mode on `command`: a name of one of `allowed`, read into `mode` with
// stages::parse_inference_mode as the flag is parsed; any other is the one error line
// "--mode must be ip or fvp<reason>, got 'x'". Shared with `bench model`.
void add_mode_option(CLI::App* command, stages::InferenceMode& mode,
                     const std::vector<stages::InferenceMode>& allowed,
                     const std::string& reason = "");

// Declares --precision: fp32 | bf16 | auto (nullopt), read as it is parsed.
void add_precision_option(CLI::App* command, stages::PrecisionChoice& precision);

// Declares --device: cpu | cuda | cuda:N, read with stages::parse_device_choice as it is parsed.
void add_device_option(CLI::App* command, stages::DeviceChoice& device);

// Declares --matcher: auto | tis | sgbm | a plugin matcher's name, read with
// stages::parse_matcher_choice as it is parsed (the registry checks a plugin's name).
void add_matcher_option(CLI::App* command, stages::MatcherChoice& matcher);

// Declares --iters, GRU iterations, a positive integer (checked as it is parsed, with the one
// error line "--iters must be >= 1, got 0"); `default_text` is shown as its default.
void add_iters_option(CLI::App* command, int64_t& iters, const std::string& default_text);

// GRU iterations without --iters: 12 (the paper's) for ip and bidirectional, 6 for fvp, where the
// embedded checkpoint's FVP at 6 iterations is more accurate than its IP at 12 (and than its FVP
// at 12) on held-out target video (data/weights/README.md, "Iterations").
int64_t default_iters(stages::InferenceMode mode);

// Declares --matcher (when offered), --weights, --random-weights, --preset, --mode, --iters,
// --precision and --device on `command`, with the current values of `flags` as defaults.
void add_matcher_flags(CLI::App* command, MatcherFlags& flags, const MatcherFlagChoices& choices);

// The embedded checkpoint that the flags fall back to without --weights (data/weights/ in the
// source tree; see data/weights/README.md): the small preset trained on synthetic video.
std::string embedded_weights_path();

// The automatic values filled in. Without --weights and --random-weights, `auto` and `tis` take
// the embedded checkpoint when the source tree has it; then `auto` is tis with weights and sgbm
// without; --precision auto becomes bf16 where the device computes bf16 natively and fp32
// elsewhere.
MatcherFlags resolve_matcher_flags(MatcherFlags flags);

// Each `--set KEY=VALUE` of infer and bench into `options`, the later one winning; throws
// std::invalid_argument "--set expects KEY=VALUE, got 'x'" for an entry without a key.
void apply_settings(const std::vector<std::string>& settings, stages::StageOptions& options);

// The flags as stage options: keys weights, random_weights, preset, iters, precision, device and
// mode (stages/matchers/network_matcher.h reads them).
stages::StageOptions matcher_stage_options(const MatcherFlags& flags);

}  // namespace tistsl::tools
