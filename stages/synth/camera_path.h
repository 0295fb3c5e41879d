// The motion of the synthetic stereo rig: smooth, bounded oscillations of position and
// orientation (a hand-held endoscope drifting over the tissue), each axis with its own seeded
// period and phase.
//
// Immutable after construction: all methods are thread-safe.
#pragma once

#include <opencv2/core.hpp>

#include "stages/synth/procedural_noise.h"
#include "stages/synth/synth_options.h"

namespace tistsl::stages {

// The pose of the left camera at one time. A point X (world, mm) is at R^T (X - centre) in the
// left camera's coordinates (x right, y down, z forward) and at that minus (baseline, 0, 0) in the
// right camera's: the rig stays rectified.
struct RigPose {
  cv::Matx33d rotation;  // camera-to-world rotation R
  cv::Vec3d centre;      // left camera centre, world mm
};

class CameraPath {
 public:
  // Draws periods and phases from `random`. Peak speeds: options.camera_speed_mm along each of
  // world x and y (a third of it along z) and options.camera_rotation_deg about each axis; the
  // swing about each axis is capped at 8 degrees (slowing the rotation of very long periods).
  CameraPath(const SynthOptions& options, SeededRandom& random);

  // The pose at time t (frames; fractional times are fine).
  RigPose pose(double t) const;

  // Upper bound of the angle between the optical axis and the world z axis, radians.
  double max_tilt_rad() const;

 private:
  struct Oscillation {
    double amplitude;  // mm or radians
    double omega;      // radians per frame
    double phase;      // radians

    double at(double t) const;
  };

  Oscillation position_[3]{};  // x, y, z, mm
  Oscillation angle_[3]{};     // about x, y, z, radians
};

}  // namespace tistsl::stages
