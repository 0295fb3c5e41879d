// KITTI stereo 2012 and 2015 (a `training/` or `testing/` folder) as a Dataset.
//
// Layouts: 2015 `image_2/` (left) + `image_3/` (right), ground truth `disp_occ_0/`
// (`disp_noc_0/` with KittiOptions::non_occluded); 2012 `colored_0/` + `colored_1/`, ground truth
// `disp_occ/` (`disp_noc/`). Frames are `NNNNNN_MM.png`; each scene NNNNNN is one sequence of its
// frames in MM order (the stereo release has _10 and _11; the multi-view release _00 to _20).
// Only frames _10 carry ground truth (PNG16, value / 256, 0 = unknown), when the file exists.
// No geometry (KITTI ships calibration separately). Sequence names are the scene numbers
// ("000046"), frame names the file stems ("000046_10").
#pragma once

#include <string>

#include "stages/datasets/dataset.h"

namespace tistsl::stages {

struct KittiOptions {
  bool non_occluded = false;  // read disp_noc* (non-occluded pixels only) instead of disp_occ*
};

// True when `root` has image_2/ + image_3/ or colored_0/ + colored_1/.
bool looks_like_kitti(const std::string& root);

// Throws std::runtime_error("KITTI dataset 'ROOT': RULE") when neither folder pair is present, a
// folder holds no NNNNNN_MM.png frames, or a left frame has no right frame.
Dataset open_kitti(const std::string& root, const KittiOptions& options = {});

}  // namespace tistsl::stages
