// The rectified Hamlyn release (Recasens et al., Endo-Depth-and-Motion) as a Dataset.
//
// Layout: `rectifiedXX/{image01,image02,depth01}/NNNNNNNNNN.{jpg,png}` +
// `rectifiedXX/intrinsics.txt`; image01 is the left camera, image02 the right, depth01 the left
// depth. `root` is the folder of rectifiedXX folders or one of them; each is a sequence named
// "rectifiedXX", frames in natural order named by their stems. Ground truth: depth01 holds uint16
// depth in mm computed by the Libelas matcher (pseudo ground truth), valid in 1..300 mm; it is
// turned into disparity = f * B / depth (0 outside the valid range). f is intrinsics.txt's K(0,0)
// (the file holds a 3x3 K, or a 3x4 P of which the first three columns are K). The release does not
// state the baseline B: HamlynOptions::baseline_mm gives it; otherwise it is taken from a 3x4 P
// whose last column is the right camera's -f * B (KITTI style), and a sequence with depth01/ but
// neither is an error. Frames without a depth file are unlabelled; geometry() is the rectified
// geometry when B is known.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "stages/datasets/dataset.h"

namespace tistsl::stages {

// Hamlyn's valid depth range, mm.
constexpr double kHamlynMinDepthMm = 1.0;
constexpr double kHamlynMaxDepthMm = 300.0;

struct HamlynOptions {
  double baseline_mm = 0.0;            // stereo baseline, mm; 0 = from intrinsics.txt (3x4 form)
  std::size_t max_frames = 0;          // first N frames of each sequence; 0 = all
  std::vector<std::string> sequences;  // names to open ("rectified01"); empty = all
};

// True when `root` is a rectifiedXX folder (image01/ + image02/) or holds one.
bool looks_like_hamlyn(const std::string& root);

// Throws std::runtime_error("Hamlyn dataset 'ROOT': RULE") when no sequence is found, a requested
// one is missing, image01 and image02 hold different frame counts or names, intrinsics.txt is
// missing or malformed, or the baseline is needed and unknown; std::invalid_argument for a
// negative or non-finite baseline.
Dataset open_hamlyn(const std::string& root, const HamlynOptions& options = {});

}  // namespace tistsl::stages
