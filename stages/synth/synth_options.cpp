#include "stages/synth/synth_options.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace tistsl::stages {

namespace {

constexpr double kPi = 3.14159265358979323846;

template <typename T>
void require(bool rule_holds, const std::string& name, const std::string& rule, T value) {
  if (rule_holds) return;
  std::ostringstream message;
  message << "synth option " << name << " must be " << rule << ", got " << value;
  throw std::invalid_argument(message.str());
}

bool finite_in(double value, double low, double high) {
  return std::isfinite(value) && value >= low && value <= high;
}

}  // namespace

double synth_focal_px(const SynthOptions& options) {
  if (options.focal_px > 0.0) return options.focal_px;
  return 0.5 * options.width / std::tan(0.5 * options.fov_deg * kPi / 180.0);
}

void validate_synth_options(const SynthOptions& o) {
  require(o.width >= 16 && o.width <= 8192, "width", "in [16, 8192] px", o.width);
  require(o.height >= 16 && o.height <= 8192, "height", "in [16, 8192] px", o.height);
  require(o.frames >= 1 && o.frames <= 100000, "frames", "in [1, 100000]", o.frames);
  require(finite_in(o.min_depth_mm, 1e-3, 1e6), "min_depth_mm", "finite and in [0.001, 1e6] mm",
          o.min_depth_mm);
  require(finite_in(o.max_depth_mm, o.min_depth_mm, 1e6) && o.max_depth_mm > o.min_depth_mm,
          "max_depth_mm", "finite and in (min_depth_mm, 1e6] mm", o.max_depth_mm);
  require(std::isfinite(o.baseline_mm) && o.baseline_mm > 0.0 && o.baseline_mm < o.min_depth_mm,
          "baseline_mm", "finite and in (0, min_depth_mm) mm", o.baseline_mm);
  require(o.focal_px == 0.0 || finite_in(o.focal_px, 1.0, 1e5), "focal_px",
          "0 (from fov_deg) or in [1, 1e5] px", o.focal_px);
  require(finite_in(o.fov_deg, 5.0, 120.0), "fov_deg", "in [5, 120] degrees", o.fov_deg);
  const double corner = std::atan(0.5 * std::hypot(o.width, o.height) / synth_focal_px(o));
  require(corner <= 70.0 * kPi / 180.0, "focal_px",
          "large enough for the image corners to lie within 70 degrees of the optical axis",
          synth_focal_px(o));
  require(finite_in(o.camera_speed_mm, 0.0, o.min_depth_mm / 4.0), "camera_speed_mm",
          "in [0, min_depth_mm / 4] mm per frame", o.camera_speed_mm);
  require(finite_in(o.camera_rotation_deg, 0.0, 2.0), "camera_rotation_deg",
          "in [0, 2] degrees per frame", o.camera_rotation_deg);
  require(finite_in(o.deformation_mm, 0.0, o.min_depth_mm / 4.0), "deformation_mm",
          "in [0, min_depth_mm / 4] mm", o.deformation_mm);
  require(finite_in(o.deformation_period, 2.0, 1e6), "deformation_period", "in [2, 1e6] frames",
          o.deformation_period);
  require(finite_in(o.highlight_strength, 0.0, 10.0), "highlight_strength", "in [0, 10]",
          o.highlight_strength);
  require(finite_in(o.low_texture_fraction, 0.0, 1.0), "low_texture_fraction", "in [0, 1]",
          o.low_texture_fraction);
  require(o.palette == "pink" || o.palette == "liver" || o.palette == "pale", "palette",
          "pink, liver or pale", o.palette);
  require(o.lighting == "white" || o.lighting == "warm" || o.lighting == "cool", "lighting",
          "white, warm or cool", o.lighting);
  require(finite_in(o.light_motion_mm, 0.0, o.min_depth_mm / 4.0), "light_motion_mm",
          "in [0, min_depth_mm / 4] mm", o.light_motion_mm);
  require(finite_in(o.vignetting, 0.0, 0.9), "vignetting", "in [0, 0.9]", o.vignetting);
  require(finite_in(o.noise_sigma, 0.0, 64.0), "noise_sigma", "in [0, 64] grey levels",
          o.noise_sigma);
  require(finite_in(o.shot_noise, 0.0, 4.0), "shot_noise", "in [0, 4]", o.shot_noise);
  require(finite_in(o.exposure, 0.05, 8.0), "exposure", "in [0.05, 8]", o.exposure);
  require(finite_in(o.exposure_flicker, 0.0, 1.0), "exposure_flicker", "in [0, 1]",
          o.exposure_flicker);
  require(finite_in(o.white_balance_flicker, 0.0, 1.0), "white_balance_flicker", "in [0, 1]",
          o.white_balance_flicker);
  require(o.instruments >= 0 && o.instruments <= 4, "instruments", "in [0, 4]", o.instruments);
  require(finite_in(o.instrument_radius_mm, 0.1, o.min_depth_mm / 8.0), "instrument_radius_mm",
          "in [0.1, min_depth_mm / 8] mm", o.instrument_radius_mm);
  require(finite_in(o.instrument_reflectance, 0.05, 4.0), "instrument_reflectance",
          "in [0.05, 4]", o.instrument_reflectance);
  require(finite_in(o.smoke_density, 0.0, 1.0), "smoke_density", "in [0, 1]", o.smoke_density);
  require(finite_in(o.motion_blur, 0.0, 1.0), "motion_blur", "in [0, 1]", o.motion_blur);
  require(o.blur_samples >= 2 && o.blur_samples <= 16, "blur_samples", "in [2, 16]",
          o.blur_samples);
  require(o.label_every >= 1, "label_every", ">= 1", o.label_every);
}

bool synth_frame_labelled(const SynthOptions& options, int t) {
  if (options.label_first) return t == 0;
  return t % options.label_every == 0;
}

}  // namespace tistsl::stages
