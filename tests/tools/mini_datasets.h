// Miniature SCARED and Hamlyn releases rendered from the synthetic generator (stages/synth), laid
// out as the real ones are, so protocol tests run the dataset adapters on the real code paths.
//
// SCARED: ROOT/dataset_N/keyframe_1/ with endoscope_calibration.yaml (M1 D1 M2 D2 R T of the
// synthetic rectified rig), Left_Image.png + Right_Image.png (frame 0), left_depth_map.tiff (XYZ
// of frame 0 in mm, stored X, Y, Z as SCARED does), data/rgb.mp4 (left over right) and
// data/scene_points/scene_pointsNNNNNN.tiff for every video frame (unknown = NaN).
// Hamlyn: ROOT/rectifiedXX/{image01,image02,depth01}/NNNNNNNNNN.png and intrinsics.txt (a 3x4 P
// whose last column gives the baseline); depth uint16 mm, 0 where unknown.
// Each subject / sequence has its own seed. Not thread-safe for one root.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tistsl::testing {

struct MiniDatasetOptions {
  int width = 128;     // one view, px
  int height = 96;     // px
  int frames = 6;      // video frames per keyframe / sequence
  uint64_t seed = 11;  // seed of the first subject / sequence; the next ones add 1
};

// Writes dataset_N/keyframe_1 for every N of `subjects` under `root`.
void write_mini_scared(const std::string& root, const std::vector<int>& subjects,
                       const MiniDatasetOptions& options = {});

// Writes one rectifiedXX folder per name under `root` (call again with other options for
// sequences of another size).
void write_mini_hamlyn(const std::string& root, const std::vector<std::string>& sequences,
                       const MiniDatasetOptions& options = {});

}  // namespace tistsl::testing
