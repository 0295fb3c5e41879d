// The stages that ship with tistsl, added to a registry by one explicit call from main.
//
// Option keys every built-in reads (StageOptions; absent keys keep the defaults):
//   sources   first, last, stride (frame range); layout (none | top-bottom | side-by-side),
//             calibration (file), rectify (bool); dataset: dataset (kind), sequence (index);
//             synthetic: width, height, frames, seed
//   matchers  tis: weights, random_weights, preset, iters, device, precision, mode;
//             sgbm: sgbm.* (stages/matchers/sgbm_matcher.h)
//   post      colour: vis.min, vis.max (px)
//   sinks     out (the run directory, required); write_disparity: png16 (bool);
//             write_video: fps
#pragma once

#include "pipeline/stage_registry.h"

namespace tistsl::pipeline {

// Throws std::invalid_argument when a built-in name is already taken.
void register_builtin_stages(StageRegistry& registry);

}  // namespace tistsl::pipeline
