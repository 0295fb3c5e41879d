#include "stages/synth/smoke.h"

#include <algorithm>
#include <cmath>

namespace tistsl::stages {

Smoke::Smoke(const SynthOptions& options, uint64_t seed)
    : density_(options.smoke_density),
      depth_mm_(0.45 * options.min_depth_mm),
      cell_mm_(0.12 * options.min_depth_mm),
      layer_a_(seed ^ 0xA1A1),
      layer_b_(seed ^ 0xB2B2) {
  SeededRandom random(seed);
  const double speed = 0.02 * options.min_depth_mm;  // mm per frame
  const double a = random.uniform(0.0, 6.283185307179586);
  const double b = a + random.uniform(1.5, 3.0);
  drift_a_ = {speed * std::cos(a), speed * std::sin(a)};
  drift_b_ = {0.6 * speed * std::cos(b), 0.6 * speed * std::sin(b)};
}

double Smoke::opacity(const cv::Matx33d& rotation, const cv::Vec3d& centre, const cv::Vec3d& origin,
                      const cv::Vec3d& direction, double t) const {
  if (!active() || direction[2] <= 0.0) return 0.0;
  const double s = (depth_mm_ - origin[2]) / direction[2];
  const cv::Vec3d world = rotation * (origin + s * direction) + centre;
  // Two layers drifting apart: the pattern moves and also changes shape.
  const double a = layer_a_.fractal((world[0] - drift_a_[0] * t) / cell_mm_,
                                    (world[1] - drift_a_[1] * t) / cell_mm_, 3, 0.5);
  const double b = layer_b_.fractal((world[0] - drift_b_[0] * t) / (0.7 * cell_mm_),
                                    (world[1] - drift_b_[1] * t) / (0.7 * cell_mm_), 3, 0.5);
  const double puff = std::clamp((0.5 * (a + b) - 0.42) / 0.2, 0.0, 1.0);
  return density_ * puff * puff * (3.0 - 2.0 * puff);
}

}  // namespace tistsl::stages
