#include "stages/synth/instruments.h"

#include <algorithm>
#include <cmath>

namespace tistsl::stages {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTowardCamera = 0.25;  // the shaft rises toward the camera by this per mm

cv::Vec3d column(const cv::Matx33d& m, int c) { return {m(0, c), m(1, c), m(2, c)}; }

}  // namespace

Instruments::Instruments(const SynthOptions& options, double focal, uint64_t seed)
    : radius_(options.instrument_radius_mm), reflectance_(options.instrument_reflectance) {
  SeededRandom random(seed);
  const double half_w = 0.5 * options.width / focal, half_h = 0.5 * options.height / focal;
  for (int i = 0; i < options.instruments; ++i) {
    Shaft shaft{};
    // Instruments come in from different sides: spread the entry angles, then jitter them.
    const double angle = 2.0 * kPi * (i + random.uniform(0.1, 0.9)) / options.instruments;
    shaft.entry_angle = {angle, random.uniform(0.05, 0.15)};
    const double z = options.min_depth_mm * random.uniform(0.5, 0.7);
    // The tip rests between the centre and the border on the side opposite the entry.
    const double reach = random.uniform(-0.4, 0.2);
    shaft.tip_rest = {-reach * half_w * z * std::cos(angle), -reach * half_h * z * std::sin(angle),
                      z};
    shaft.sway_mm = random.uniform(0.5, 1.5);
    shaft.insert_mm = random.uniform(1.0, 3.0);
    for (int k = 0; k < 3; ++k) {
      shaft.omega[k] = 2.0 * kPi / random.uniform(20.0, 50.0);
      shaft.phase[k] = random.uniform(0.0, 2.0 * kPi);
    }
    shafts_.push_back(shaft);
  }
}

std::vector<InstrumentPose> Instruments::at(double t) const {
  std::vector<InstrumentPose> poses;
  for (const Shaft& s : shafts_) {
    const double angle =
        s.entry_angle[0] + s.entry_angle[1] * std::sin(s.omega[0] * t + s.phase[0]);
    const cv::Vec3d axis =
        cv::normalize(cv::Vec3d(std::cos(angle), std::sin(angle), -kTowardCamera));
    const cv::Vec3d across = cv::normalize(cv::Vec3d(-std::sin(angle), std::cos(angle), 0.0));
    const cv::Vec3d third = axis.cross(across);
    const double insert = s.insert_mm * std::sin(s.omega[1] * t + s.phase[1]);
    const double sway = s.sway_mm * std::sin(s.omega[2] * t + s.phase[2]);
    InstrumentPose pose;
    pose.tip = s.tip_rest - insert * axis + sway * across;
    pose.frame = cv::Matx33d(axis[0], across[0], third[0], axis[1], across[1], third[1], axis[2],
                             across[2], third[2]);
    poses.push_back(pose);
  }
  return poses;
}

// Ray against a capsule without its far end: the cylinder part where the axial coordinate is
// >= 0, and the tip's sphere where it is < 0.
std::optional<InstrumentHit> Instruments::intersect(const std::vector<InstrumentPose>& poses,
                                                    const cv::Vec3d& origin,
                                                    const cv::Vec3d& direction) const {
  std::optional<InstrumentHit> best;
  const double r2 = radius_ * radius_;
  for (int i = 0; i < static_cast<int>(poses.size()); ++i) {
    const cv::Vec3d axis = column(poses[i].frame, 0);
    const cv::Vec3d w = origin - poses[i].tip;
    auto consider = [&](double s, bool cylinder) {
      if (!(s > 1e-9) || (best && s >= best->ray_parameter)) return;
      const cv::Vec3d p = origin + s * direction;
      const double along = (p - poses[i].tip).dot(axis);
      if (cylinder != (along >= 0.0)) return;
      const cv::Vec3d radial = cylinder ? (p - poses[i].tip) - along * axis : p - poses[i].tip;
      InstrumentHit hit{s, p, cv::normalize(radial), poses[i].frame.t() * (p - poses[i].tip), i};
      if (hit.normal.dot(direction) > 0.0) hit.normal = -hit.normal;
      best = hit;
    };
    // Cylinder: |w_perp + s d_perp|^2 = r^2.
    const cv::Vec3d d_perp = direction - direction.dot(axis) * axis;
    const cv::Vec3d w_perp = w - w.dot(axis) * axis;
    const double a = d_perp.dot(d_perp), b = 2.0 * d_perp.dot(w_perp);
    const double c = w_perp.dot(w_perp) - r2;
    const double disc = b * b - 4.0 * a * c;
    if (a > 1e-15 && disc >= 0.0) {
      consider((-b - std::sqrt(disc)) / (2.0 * a), true);
      consider((-b + std::sqrt(disc)) / (2.0 * a), true);
    }
    // Tip sphere: |w + s d|^2 = r^2 (direction need not be unit).
    const double sa = direction.dot(direction), sb = 2.0 * direction.dot(w);
    const double sdisc = sb * sb - 4.0 * sa * (w.dot(w) - r2);
    if (sdisc >= 0.0) {
      consider((-sb - std::sqrt(sdisc)) / (2.0 * sa), false);
      consider((-sb + std::sqrt(sdisc)) / (2.0 * sa), false);
    }
  }
  return best;
}

cv::Vec3d Instruments::moved(const InstrumentHit& hit, const InstrumentPose& later) {
  return later.tip + later.frame * hit.local;
}

// Smooth profiles throughout (no steps), so that one ray per pixel renders without aliasing and
// warps of the image by the exact disparity and flow reproduce it.
cv::Vec3d Instruments::albedo(const cv::Vec3d& local) const {
  const double along = local[0];                         // mm from the tip
  const double around = std::atan2(local[2], local[1]);  // radians about the axis
  // Jaws: brushed metal with fine grooves, blending into the dark shaft over 1 mm.
  const double groove = 0.5 + 0.5 * std::cos(2.0 * kPi * along / 1.6);
  // Instruments are close to the light (2-3 x brighter than the tissue at mid depth), hence
  // the low reflectances.
  const double metal = 0.2 + 0.08 * groove;
  const double jaw = 1.0 - std::clamp(along - 3.5, 0.0, 1.0);
  // Shaft: dark, with printed depth marks every 9 mm and three longitudinal stripes.
  const double mark = std::pow(0.5 + 0.5 * std::cos(2.0 * kPi * (along - 4.0) / 6.0), 8.0);
  const double stripe = std::pow(0.5 + 0.5 * std::cos(3.0 * around), 6.0);
  const double shaft = 0.04 + 0.2 * mark + 0.05 * stripe;
  const double grey = reflectance_ * (jaw * metal + (1.0 - jaw) * shaft);
  return {grey, grey, grey * 0.98};
}

}  // namespace tistsl::stages
