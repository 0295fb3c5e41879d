// Rigid surgical instrument shafts in front of the synthetic tissue: each a cylinder of radius
// instrument_radius_mm with a hemispherical tip, entering from an image border and moving on its
// own (insertion, sway, rotation about the entry). Defined in the left camera's frame, as a
// surgeon's instrument moves relative to the endoscope; tips stay at 50-70% of the nearest
// tissue depth, so the shafts are always in front of the tissue.
//
// Exact ground truth: a pixel on an instrument gets the disparity f B / Z of the point its ray
// hits, and the flow of that point under the instrument's rigid motion to the next frame.
// Immutable after construction: thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "stages/synth/procedural_noise.h"
#include "stages/synth/synth_options.h"

namespace tistsl::stages {

// One instrument at one time: tip position and an orthonormal frame (axis = from the tip out of
// the image), left camera coordinates, mm.
struct InstrumentPose {
  cv::Vec3d tip;
  cv::Matx33d frame;  // columns: axis, and two directions across it
};

struct InstrumentHit {
  double ray_parameter;  // s with point = origin + s * direction
  cv::Vec3d point;       // left camera coordinates, mm
  cv::Vec3d normal;      // unit, facing the ray's origin
  cv::Vec3d local;       // the point in the instrument's frame (moves rigidly with it)
  int index;             // which instrument
};

class Instruments {
 public:
  // `focal` and `size` place the entry points at the image border.
  Instruments(const SynthOptions& options, double focal, uint64_t seed);

  int count() const { return static_cast<int>(shafts_.size()); }
  // Every instrument at time t (frames; fractional times are fine).
  std::vector<InstrumentPose> at(double t) const;

  // The nearest instrument point on origin + s * direction, s > 0, in left camera coordinates.
  std::optional<InstrumentHit> intersect(const std::vector<InstrumentPose>& poses,
                                         const cv::Vec3d& origin, const cv::Vec3d& direction) const;

  // The hit's point moved rigidly to pose `later` of the same instrument.
  static cv::Vec3d moved(const InstrumentHit& hit, const InstrumentPose& later);

  // Reflectance (B, G, R) in [0, 1] at a point of the instrument's frame: brushed metal jaws
  // (first 4 mm), a dark shaft with printed depth marks every 6 mm and three stripes, all scaled
  // by instrument_reflectance (the specular highlights are not).
  cv::Vec3d albedo(const cv::Vec3d& local) const;

 private:
  struct Shaft {
    cv::Vec2d entry_angle;  // angle of the axis in the image plane (radians), sway amplitude
    cv::Vec3d tip_rest;     // mm
    double sway_mm, insert_mm, omega[3], phase[3];
  };

  double radius_;
  double reflectance_;
  std::vector<Shaft> shafts_;
};

}  // namespace tistsl::stages
