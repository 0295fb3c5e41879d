// The TiS-TSL network as a matcher stage, in image (IP) or streaming forward (FVP) mode.
//
// This header is LibTorch-free; network_matcher_model.h builds the stage around a model object.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "stages/matchers/inference_mode.h"
#include "stages/network/device_choice.h"
#include "stages/network/precision_choice.h"
#include "stages/stage.h"

namespace tistsl::stages {

struct NetworkMatcherOptions {
  std::string weights;          // safetensors file; empty only with random_weights
  bool random_weights = false;  // smoke runs without a checkpoint (output is meaningless)
  std::string preset;           // architecture; empty = inferred from the weights file
  int64_t iters = 12;           // GRU iterations at inference (paper: 12)
  DeviceChoice device;          // cpu | cuda | cuda:N
  PrecisionChoice precision = Precision::kFloat32;  // nullopt = auto (network/precision.h)
  bool temporal = true;  // FVP: each frame fuses the states of the frame before; false = IP
  // TisOptions::temporal_filter / temporal_filter_px instead of the weights' own; -1 = theirs.
  double temporal_filter = -1;
  double temporal_filter_px = -1;
};

// Keys "weights", "random_weights", "preset", "iters", "device", "precision", "mode"
// (ip | fvp; "bidirectional" means fvp, the graph runs the backward branch), "temporal_filter"
// and "temporal_filter_px". Throws
// std::invalid_argument naming the key and the rule.
NetworkMatcherOptions network_matcher_options_from(const StageOptions& options);

// Loads the weights (or seeds random ones) on the device. The stage is kSerial: one model
// instance runs one frame at a time and, temporal, carries the frame's TemporalState to the
// next. process() pads as the official evaluation does (replicate to a multiple of 32), runs
// under torch::InferenceMode at the chosen precision and crops back; reset() and begin() drop the
// state. Throws std::invalid_argument for bad options and as load_network does for bad weights.
std::unique_ptr<MatcherStage> create_network_matcher(const NetworkMatcherOptions& options);

}  // namespace tistsl::stages
