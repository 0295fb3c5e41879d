#include "stages/synth/camera_path.h"

#include <algorithm>
#include <cmath>

namespace tistsl::stages {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxSwing = 8.0 * kPi / 180.0;  // radians; keeps every ray well off 90 degrees

cv::Matx33d rotation_x(double a) {
  return {1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a)};
}
cv::Matx33d rotation_y(double a) {
  return {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)};
}
cv::Matx33d rotation_z(double a) {
  return {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1};
}

}  // namespace

double CameraPath::Oscillation::at(double t) const {
  return amplitude * std::sin(omega * t + phase);
}

// An oscillation a * sin(w t + p) has peak speed a * w: amplitudes follow from the peak speeds.
CameraPath::CameraPath(const SynthOptions& options, SeededRandom& random) {
  const double speeds[3] = {options.camera_speed_mm, options.camera_speed_mm,
                            options.camera_speed_mm / 3.0};
  const double rotation_speed = options.camera_rotation_deg * kPi / 180.0;
  for (int axis = 0; axis < 3; ++axis) {
    const double omega = 2.0 * kPi / random.uniform(48.0, 96.0);
    position_[axis] = {speeds[axis] / omega, omega, random.uniform(0.0, 2.0 * kPi)};
  }
  // The approach and retreat never bring the camera closer than 3/4 of the nearest depth.
  if (position_[2].amplitude > 0.25 * options.min_depth_mm) {
    position_[2].amplitude = 0.25 * options.min_depth_mm;
  }
  for (int axis = 0; axis < 3; ++axis) {
    const double omega = 2.0 * kPi / random.uniform(48.0, 96.0);
    const double amplitude = std::min(rotation_speed / omega, kMaxSwing);
    angle_[axis] = {amplitude, omega, random.uniform(0.0, 2.0 * kPi)};
  }
}

RigPose CameraPath::pose(double t) const {
  RigPose pose;
  // Roll about z comes last, so only the x and y angles tilt the optical axis off world z.
  pose.rotation =
      rotation_z(angle_[2].at(t)) * rotation_y(angle_[1].at(t)) * rotation_x(angle_[0].at(t));
  pose.centre = cv::Vec3d(position_[0].at(t), position_[1].at(t), position_[2].at(t));
  return pose;
}

double CameraPath::max_tilt_rad() const { return angle_[0].amplitude + angle_[1].amplitude; }

}  // namespace tistsl::stages
