// The organ-like surface of the synthetic video: a smooth height field that breathes and slides,
// with texture attached to material coordinates so that every surface point can be followed
// exactly through time.
//
// A material point (u, v) (mm) sits at world position position(u, v, t) at time t (frames):
//   (X, Y) = lateral(u, v, t), two exactly invertible shears (a sliding of the tissue),
//   Z      = height(u, v, t) = mid + half * squash(relief(u, v, t) / half), where relief is a tilt
//            plus Gaussian bumps whose amplitudes breathe, and squash(x) = x / sqrt(1 + x^2), so
//            that min_depth_mm < Z < max_depth_mm always.
// World axes: x right, y down, z away from the camera (the rig looks along +z).
// The relief is flattened at construction, when needed, until |grad Z| * max_ray_tangent <= 0.9:
// then every ray whose angle from the z axis has a tangent up to max_ray_tangent meets the surface
// exactly once, so the surface never hides part of itself from either camera (no occlusions).
// Immutable after construction: all methods are thread-safe.
#pragma once

#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "stages/synth/procedural_noise.h"
#include "stages/synth/synth_options.h"

namespace tistsl::stages {

// The surface frozen at one time t: what one frame's rays see. A self-contained value, cheap to
// make once per frame (the time-dependent terms are evaluated once); immutable and thread-safe.
class SurfaceShape {
 public:
  struct Hit {
    cv::Vec2d material;    // (u, v) of the surface point, mm
    double ray_parameter;  // s with point = origin + s * direction
    int iterations;        // solver steps used
  };

  struct Point {
    cv::Vec3d position;  // world mm
    cv::Vec3d normal;    // unit, facing the camera (negative z component)
  };

  // The first (and only) surface point on the ray origin + s * direction, s > 0; direction.z
  // must be > 0. Converges to |s change| < 1e-9 mm from `start` (a guess of s, e.g. the
  // neighbouring pixel's; NaN = from mid depth), and gives the same point from any start to
  // within that tolerance. Throws std::runtime_error when the solver does not converge (a ray
  // outside the promised tangent bound).
  Hit intersect(const cv::Vec3d& origin, const cv::Vec3d& direction,
                double start = std::numeric_limits<double>::quiet_NaN()) const;

  cv::Vec3d position(const cv::Vec2d& material) const;     // world mm
  cv::Vec2d material_at(const cv::Vec2d& world_xy) const;  // inverse of the sliding
  double height(const cv::Vec2d& material) const;          // world Z, mm
  // Position and normal together, the normal from the exact derivatives.
  Point point(const cv::Vec2d& material) const;
  cv::Vec3d normal(const cv::Vec2d& material) const { return point(material).normal; }

 private:
  friend class DeformingSurface;

  struct Bump {
    cv::Vec2d centre;       // material coordinates, mm
    double inv_two_sigma2;  // 1 / (2 sigma^2), 1/mm^2
    double amplitude;       // height at this time, mm, relief scale applied
  };
  struct Shear {
    double amplitude;  // displacement at this time, mm
    double offset;     // spatial phase, radians
  };

  cv::Vec2d lateral(const cv::Vec2d& material) const;

  double mid_ = 0.0, half_ = 0.0;  // mm
  cv::Vec2d tilt_;                 // relief slope, relief scale applied
  std::vector<Bump> bumps_;
  Shear shear_x_{}, shear_y_{};
  double wave_number_ = 0.0;  // of the shears, radians per mm
};

class DeformingSurface {
 public:
  // Draws the bumps and the sliding from `random`. `max_ray_tangent` bounds the tangent of the
  // angle between any camera ray and the world z axis (see above).
  DeformingSurface(const SynthOptions& options, double max_ray_tangent, SeededRandom& random);

  // The surface at time t (frames; fractional times are fine).
  SurfaceShape at(double t) const;

  // Shorthands for at(t).position(material) and so on.
  cv::Vec3d position(const cv::Vec2d& material, double t) const { return at(t).position(material); }
  cv::Vec2d material_at(const cv::Vec2d& world_xy, double t) const {
    return at(t).material_at(world_xy);
  }
  double height(const cv::Vec2d& material, double t) const { return at(t).height(material); }

  // Factor (0, 1] by which the relief was flattened to keep the slope bound.
  double relief_scale() const { return relief_scale_; }
  // Upper bound of |grad Z| over all points and times, after flattening.
  double slope_bound() const { return slope_bound_; }

 private:
  struct Bump {
    cv::Vec2d centre;  // material coordinates, mm
    double sigma;      // mm
    double amplitude;  // mean height, mm (negative = towards the camera)
    double breathing;  // amplitude of its oscillation, mm
    double phase;      // radians
  };
  struct Shear {
    double amplitude;  // peak displacement, mm
    double phase;      // temporal phase, radians
    double offset;     // spatial phase, radians
  };

  double raw_slope_bound() const;

  double mid_ = 0.0;    // mm
  double half_ = 0.0;   // mm
  double omega_ = 0.0;  // breathing angular frequency, radians per frame
  cv::Vec2d tilt_;      // relief slope, mm per mm
  std::vector<Bump> bumps_;
  Shear shear_x_{}, shear_y_{};
  double wave_number_ = 0.0;  // of the shears, radians per mm
  double relief_scale_ = 1.0;
  double slope_bound_ = 0.0;
};

}  // namespace tistsl::stages
