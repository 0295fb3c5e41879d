// The matcher flags that `infer`, `bench` and `predict` share, declared once, and the one rule
// that fills their automatic values.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "stages/stage.h"

namespace tistsl::tools {

struct MatcherFlags {
  std::string matcher = "auto";    // tis | sgbm | plugin; auto: tis with weights, else sgbm
  std::string weights;             // safetensors checkpoint; none: the embedded one (tis, auto)
  bool random_weights = false;     // tis with seeded random weights (smoke runs)
  std::string preset;              // tis architecture; default: read from the weights
  std::string mode = "fvp";        // ip | fvp | bidirectional, as the command allows
  int64_t iters = 12;              // GRU iterations (paper: 12 at inference)
  std::string precision = "auto";  // fp32 | bf16 | auto (stages/network/precision.h)
  std::string device = "cpu";      // cpu | cuda | cuda:N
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
  std::string modes = "ip | fvp | bidirectional";
};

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

// The flags as stage options: keys weights, random_weights, preset, iters, precision, device and
// mode (stages/matchers/network_matcher.h reads them).
stages::StageOptions matcher_stage_options(const MatcherFlags& flags);

}  // namespace tistsl::tools
