// Middlebury stereo scenes, 2003 and 2014 layouts, as a Dataset of 1-frame sequences.
//
// A scene folder is recognised by its images:
//   2014 / MiddEval3: `im0.png` (left) + `im1.png` (right), ground truth `disp0.pfm` or
//        `disp0GT.pfm` (pixels, inf = unknown), geometry from `calib.txt` (cam0, doffs, baseline
//        in mm): Q maps disparity d to depth f * baseline / (d + doffs);
//   2003: `im2.png` + `im6.png` with `disp2.png` (value / 4: cones, teddy) or `disp2.pgm`
//        (value / 8: venus and the 2001 scenes), or `im3.png` + `im4.png` with `disp3.pgm`
//        (value / 16: tsukuba); stored 0 = unknown; no geometry.
// `root` may be one scene folder, a folder of scenes, or a folder of folders of scenes
// (MiddEval3's `trainingQ/Adirondack`). Sequence names are the scene folders relative to `root`
// (the folder's own name when root is the scene); the frame name is the scene folder's name.
#pragma once

#include <string>

#include "stages/datasets/dataset.h"

namespace tistsl::stages {

struct MiddleburyOptions {
  double disparity_scale = 0.0;  // 2003 ground truth: stored value / scale = px; 0 = by file name
};

// True when `root` holds at least one scene folder as above (searched as open_middlebury does).
bool looks_like_middlebury(const std::string& root);

// Throws std::runtime_error("Middlebury dataset 'ROOT': RULE") when no scene is found or a
// calib.txt is malformed; std::invalid_argument for a negative or non-finite scale.
Dataset open_middlebury(const std::string& root, const MiddleburyOptions& options = {});

}  // namespace tistsl::stages
