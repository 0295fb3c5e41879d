#include "stages/synth/deforming_surface.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kBumps = 9;
constexpr double kContraction = 0.9;  // promised bound of |grad Z| * ray tangent
constexpr int kMaxSolverSteps = 80;

double squash(double x) { return x / std::sqrt(1.0 + x * x); }

}  // namespace

DeformingSurface::DeformingSurface(const SynthOptions& options, double max_ray_tangent,
                                   SeededRandom& random) {
  mid_ = 0.5 * (options.min_depth_mm + options.max_depth_mm);
  half_ = 0.5 * (options.max_depth_mm - options.min_depth_mm);
  omega_ = 2.0 * kPi / options.deformation_period;
  // Half the visible width at mid depth: features are sized relative to what the camera sees.
  const double scale = mid_ * 0.5 * options.width / synth_focal_px(options);
  // A tilted plane gives most of the depth range (gently); bumps add broad, gentle relief.
  const double tilt_angle = random.uniform(0.0, 2.0 * kPi);
  const double tilt = 0.9 * half_ / scale;
  tilt_ = cv::Vec2d(tilt * std::cos(tilt_angle), tilt * std::sin(tilt_angle));
  for (int i = 0; i < kBumps; ++i) {
    Bump bump{};
    bump.centre = cv::Vec2d(random.uniform(-1.5, 1.5) * scale, random.uniform(-1.5, 1.5) * scale);
    bump.sigma = random.uniform(0.4, 0.8) * scale;
    // Mostly bulges towards the camera, as an organ's surface.
    bump.amplitude = (random.uniform() < 0.75 ? -1.0 : 1.0) * random.uniform(0.15, 0.4) * half_;
    bump.breathing = options.deformation_mm * random.uniform(0.5, 1.0);
    bump.phase = random.uniform(0.0, 2.0 * kPi);
    bumps_.push_back(bump);
  }
  wave_number_ = 2.0 * kPi / (2.5 * scale);
  shear_x_ = {options.deformation_mm * random.uniform(0.5, 1.0), random.uniform(0.0, 2.0 * kPi),
              random.uniform(0.0, 2.0 * kPi)};
  shear_y_ = {options.deformation_mm * random.uniform(0.5, 1.0), random.uniform(0.0, 2.0 * kPi),
              random.uniform(0.0, 2.0 * kPi)};
  // |grad_xy Z| <= relief_scale * |grad_uv relief| * |d(u,v)/d(X,Y)|; squash' <= 1, and each
  // shear's inverse has norm <= 1 + amplitude * wave number.
  const double inverse_norm =
      (1.0 + shear_x_.amplitude * wave_number_) * (1.0 + shear_y_.amplitude * wave_number_);
  const double unscaled = raw_slope_bound() * inverse_norm;
  relief_scale_ = std::min(1.0, kContraction / (unscaled * max_ray_tangent));
  slope_bound_ = relief_scale_ * unscaled;
}

// Max over material points of |tilt + sum_i amplitude_i grad g_i| + sum_i breathing_i |grad g_i|,
// which bounds |grad relief| at every time (g_i is bump i's unit Gaussian). Sampled on a grid
// finer than the narrowest bump, with a margin for what falls between grid points.
double DeformingSurface::raw_slope_bound() const {
  double low = 0.0, high = 0.0, step = 1e30;
  for (const Bump& bump : bumps_) {
    low = std::min(low, std::min(bump.centre[0], bump.centre[1]) - 4.0 * bump.sigma);
    high = std::max(high, std::max(bump.centre[0], bump.centre[1]) + 4.0 * bump.sigma);
    step = std::min(step, bump.sigma / 8.0);
  }
  double bound = cv::norm(tilt_);
  for (double u = low; u <= high; u += step) {
    for (double v = low; v <= high; v += step) {
      cv::Vec2d mean_gradient = tilt_;
      double breathing = 0.0;
      for (const Bump& bump : bumps_) {
        const cv::Vec2d d = cv::Vec2d(u, v) - bump.centre;
        const double inv_sigma2 = 1.0 / (bump.sigma * bump.sigma);
        const cv::Vec2d gradient = -d * inv_sigma2 * std::exp(-0.5 * d.dot(d) * inv_sigma2);
        mean_gradient += bump.amplitude * gradient;
        breathing += bump.breathing * cv::norm(gradient);
      }
      bound = std::max(bound, cv::norm(mean_gradient) + breathing);
    }
  }
  return 1.05 * bound;
}

SurfaceShape DeformingSurface::at(double t) const {
  SurfaceShape shape;
  shape.mid_ = mid_;
  shape.half_ = half_;
  shape.tilt_ = relief_scale_ * tilt_;
  for (const Bump& bump : bumps_) {
    const double amplitude = bump.amplitude + bump.breathing * std::sin(omega_ * t + bump.phase);
    shape.bumps_.push_back(
        {bump.centre, 1.0 / (2.0 * bump.sigma * bump.sigma), relief_scale_ * amplitude});
  }
  shape.shear_x_ = {shear_x_.amplitude * std::sin(omega_ * t + shear_x_.phase), shear_x_.offset};
  shape.shear_y_ = {shear_y_.amplitude * std::sin(omega_ * t + shear_y_.phase), shear_y_.offset};
  shape.wave_number_ = wave_number_;
  return shape;
}

cv::Vec2d SurfaceShape::lateral(const cv::Vec2d& material) const {
  const double x =
      material[0] + shear_x_.amplitude * std::sin(wave_number_ * material[1] + shear_x_.offset);
  const double y = material[1] + shear_y_.amplitude * std::sin(wave_number_ * x + shear_y_.offset);
  return {x, y};
}

cv::Vec2d SurfaceShape::material_at(const cv::Vec2d& world_xy) const {
  const double v =
      world_xy[1] - shear_y_.amplitude * std::sin(wave_number_ * world_xy[0] + shear_y_.offset);
  const double u = world_xy[0] - shear_x_.amplitude * std::sin(wave_number_ * v + shear_x_.offset);
  return {u, v};
}

double SurfaceShape::height(const cv::Vec2d& material) const {
  double relief = tilt_.dot(material);
  for (const Bump& bump : bumps_) {
    const cv::Vec2d d = material - bump.centre;
    relief += bump.amplitude * std::exp(-d.dot(d) * bump.inv_two_sigma2);
  }
  return mid_ + half_ * squash(relief / half_);
}

cv::Vec3d SurfaceShape::position(const cv::Vec2d& material) const {
  const cv::Vec2d xy = lateral(material);
  return {xy[0], xy[1], height(material)};
}

// Tangents d(position)/du and d(position)/dv from the chain rule through both shears and the
// squashed relief; the normal is their cross product.
SurfaceShape::Point SurfaceShape::point(const cv::Vec2d& material) const {
  const double phase_x = wave_number_ * material[1] + shear_x_.offset;
  const double x = material[0] + shear_x_.amplitude * std::sin(phase_x);
  const double phase_y = wave_number_ * x + shear_y_.offset;
  const double y = material[1] + shear_y_.amplitude * std::sin(phase_y);
  const double dx_dv = shear_x_.amplitude * wave_number_ * std::cos(phase_x);
  const double dy_dx = shear_y_.amplitude * wave_number_ * std::cos(phase_y);
  double relief = tilt_.dot(material);
  cv::Vec2d relief_gradient = tilt_;
  for (const Bump& bump : bumps_) {
    const cv::Vec2d d = material - bump.centre;
    const double value = bump.amplitude * std::exp(-d.dot(d) * bump.inv_two_sigma2);
    relief += value;
    relief_gradient -= d * (2.0 * bump.inv_two_sigma2 * value);
  }
  const double r = relief / half_;
  const double squash_slope = 1.0 / ((1.0 + r * r) * std::sqrt(1.0 + r * r));
  const cv::Vec3d along_u(1.0, dy_dx, squash_slope * relief_gradient[0]);
  const cv::Vec3d along_v(dx_dv, 1.0 + dy_dx * dx_dv, squash_slope * relief_gradient[1]);
  cv::Vec3d n = along_u.cross(along_v);
  if (n[2] > 0.0) n = -n;
  return {cv::Vec3d(x, y, mid_ + half_ * r / std::sqrt(1.0 + r * r)), cv::normalize(n)};
}

// Solves h(s) = (Z(s) - origin.z) / direction.z - s = 0, where Z(s) is the surface height under
// the ray point at s. The slope bound makes h' lie in [-1.9, -0.1]: one root, and secant steps,
// clamped to what that derivative range allows, converge in a few iterations.
SurfaceShape::Hit SurfaceShape::intersect(const cv::Vec3d& origin, const cv::Vec3d& direction,
                                          double start) const {
  const auto material_on_ray = [&](double s) {
    return material_at(cv::Vec2d(origin[0] + s * direction[0], origin[1] + s * direction[1]));
  };
  const auto residual = [&](double s) {
    return (height(material_on_ray(s)) - origin[2]) / direction[2] - s;
  };
  double s_prev = std::isfinite(start) ? start : (mid_ - origin[2]) / direction[2];
  double h_prev = residual(s_prev);
  double s = s_prev + h_prev;
  for (int step = 1; step <= kMaxSolverSteps; ++step) {
    const double h = residual(s);
    const double max_step = std::abs(h) / (1.0 - kContraction) * 1.01;
    double next = s + h;  // the plain fixed-point step, a contraction
    const double denominator = h - h_prev;
    if (denominator != 0.0) {
      const double secant = s - h * (s - s_prev) / denominator;
      if (std::isfinite(secant) && (secant - s) * h >= 0.0 && std::abs(secant - s) <= max_step) {
        next = secant;
      }
    }
    s_prev = s;
    h_prev = h;
    s = next;
    if (std::abs(s - s_prev) < 1e-9 && std::abs(h) < 1e-9) {
      return {material_on_ray(s), s, step};
    }
  }
  throw std::runtime_error("synthetic surface: ray does not converge onto the surface after " +
                           std::to_string(kMaxSolverSteps) + " steps");
}

}  // namespace tistsl::stages
