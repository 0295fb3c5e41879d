// Scene Flow (FlyingThings3D, Monkaa, Driving) as a Dataset; ground truth is left disparity PFM.
//
// Two layouts:
//   tree (as released): `frames_cleanpass/` (or `frames_finalpass/`) holding, at any depth, folders
//       with `left/` + `right/` images, e.g. `frames_cleanpass/TRAIN/A/0000/left/0006.png`; ground
//       truth at the same relative path under `disparity/`, `left/NAME.pfm`. Each such folder is a
//       sequence named by its relative path ("TRAIN/A/0000"), frames in natural order;
//   flat (samples, flattened exports): `RGB_cleanpass/` (or `RGB_finalpass/`)
//   `{left,right}/NAME.png`
//       with `disparity/left/NAME.pfm`. The frames of a flat folder are unrelated images, so each
//       is a 1-frame sequence named NAME.
// A frame without its PFM is unlabelled. PFM values read exactly as stored (see stages/io/pfm.h);
// inf or non-positive values read as 0 (unknown).
#pragma once

#include <string>

#include "stages/datasets/dataset.h"

namespace tistsl::stages {

struct SceneFlowOptions {
  bool final_pass = false;  // read the final pass (motion blur, lighting) instead of the clean one
};

// True when `root` has frames_cleanpass/, frames_finalpass/, RGB_cleanpass/ or RGB_finalpass/.
bool looks_like_scene_flow(const std::string& root);

// Throws std::runtime_error("Scene Flow dataset 'ROOT': RULE") when the pass folder is missing,
// holds no left/ + right/ pair, or a left image has no right image.
Dataset open_scene_flow(const std::string& root, const SceneFlowOptions& options = {});

}  // namespace tistsl::stages
