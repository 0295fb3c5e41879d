// Surgical smoke: a translucent haze layer on a plane at 45% of the nearest tissue depth in
// front of the left camera, its density a fractal noise in world coordinates that drifts and
// changes over time. Both views see the same layer (each through its own ray), so the haze is
// consistent between views and frames like real smoke, and the opaque surface behind it keeps
// its exact disparity.
//
// Immutable after construction: thread-safe.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "stages/synth/procedural_noise.h"
#include "stages/synth/synth_options.h"

namespace tistsl::stages {

class Smoke {
 public:
  Smoke(const SynthOptions& options, uint64_t seed);

  bool active() const { return density_ > 0.0; }
  // Opacity in [0, density] where the ray origin + s * direction (rig frame at time t:
  // `rotation`, `centre` as RigPose, origin and direction in left camera coordinates) crosses
  // the haze plane.
  double opacity(const cv::Matx33d& rotation, const cv::Vec3d& centre, const cv::Vec3d& origin,
                 const cv::Vec3d& direction, double t) const;

 private:
  double density_, depth_mm_, cell_mm_;
  cv::Vec2d drift_a_, drift_b_;  // mm per frame of the two noise layers
  ValueNoise layer_a_, layer_b_;
};

}  // namespace tistsl::stages
