#include "stages/synth/tissue_texture.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace tistsl::stages {

namespace {

constexpr double kFlatBlend = 0.04;  // width of the blend at a low-texture patch's border

// The palette families (SynthOptions::palette), BGR: the light tone, the deep tone, vessels.
struct Palette {
  cv::Vec3d light, deep, vessel;
};

Palette palette_of(const std::string& name) {
  if (name == "liver") return {{0.16, 0.22, 0.62}, {0.08, 0.09, 0.40}, {0.10, 0.04, 0.22}};
  if (name == "pale") return {{0.55, 0.72, 0.92}, {0.38, 0.52, 0.80}, {0.30, 0.16, 0.50}};
  return {{0.40, 0.44, 0.86}, {0.20, 0.17, 0.60}, {0.20, 0.07, 0.36}};  // pink
}

double smoothstep(double low, double high, double x) {
  const double t = std::clamp((x - low) / (high - low), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// exp(-(ridge / width)^2) around the 0.5 level set of a noise field: thin winding lines.
double ridge_line(double value, double width) {
  const double d = (value - 0.5) / width;
  return std::exp(-d * d);
}

}  // namespace

TissueTexture::TissueTexture(const SynthOptions& options, uint64_t seed)
    : cell_mm_(3.0 * options.max_depth_mm / synth_focal_px(options)),
      flat_threshold_(0.0),
      tone_(seed ^ 0x1111),
      detail_(seed ^ 0x2222),
      vessels_(seed ^ 0x3333),
      capillaries_(seed ^ 0x4444),
      mask_(seed ^ 0x5555),
      wet_(seed ^ 0x6666) {
  const Palette palette = palette_of(options.palette);
  light_ = palette.light;
  deep_ = palette.deep;
  vessel_ = palette.vessel;
  // The mask's quantile at the requested share, measured over what the camera sees at mid depth
  // (the mask varies slowly, so a global quantile could leave the view all flat or all textured).
  if (options.low_texture_fraction <= 0.0) {
    flat_threshold_ = -1.0;
  } else if (options.low_texture_fraction >= 1.0) {
    flat_threshold_ = 2.0;
  } else {
    const double mid = 0.5 * (options.min_depth_mm + options.max_depth_mm);
    const double half_width = mid * 0.5 * options.width / synth_focal_px(options);
    const double half_height = half_width * options.height / options.width;
    std::vector<double> samples;
    for (int i = 0; i < 64; ++i) {
      for (int j = 0; j < 64; ++j) {
        samples.push_back(
            mask_value({half_width * (i / 31.5 - 1.0), half_height * (j / 31.5 - 1.0)}));
      }
    }
    const auto rank = static_cast<std::size_t>(options.low_texture_fraction * samples.size());
    std::nth_element(samples.begin(), samples.begin() + rank, samples.end());
    flat_threshold_ = samples[rank];
  }
}

double TissueTexture::mask_value(const cv::Vec2d& material) const {
  const double cell = 20.0 * cell_mm_;
  return mask_.fractal(material[0] / cell, material[1] / cell, 2, 0.6);
}

cv::Vec2d TissueTexture::wet_slope(const cv::Vec2d& material) const {
  constexpr double kCells = 4.0;   // feature size of the micro-relief, finest-detail cells
  constexpr double kSlope = 0.35;  // slope per unit of noise gradient (in noise cells)
  const double cell = kCells * cell_mm_;
  double gradient[2];
  wet_.fractal(material[0] / cell, material[1] / cell, 2, 0.5, gradient);
  return cv::Vec2d(gradient[0], gradient[1]) * kSlope;
}

double TissueTexture::flatness(const cv::Vec2d& material) const {
  const double m = mask_value(material);
  return 1.0 - smoothstep(flat_threshold_ - kFlatBlend, flat_threshold_ + kFlatBlend, m);
}

cv::Vec3d TissueTexture::albedo(const cv::Vec2d& material) const {
  const double u = material[0] / cell_mm_;  // in lattice cells of the finest detail
  const double v = material[1] / cell_mm_;
  const double texture = 1.0 - 0.96 * flatness(material);
  const double tone = tone_.fractal(u / 24.0, v / 24.0, 2, 0.5);
  cv::Vec3d colour = light_ + smoothstep(0.25, 0.75, tone) * (deep_ - light_);
  const double detail = detail_.fractal(u / 8.0, v / 8.0, 4, 0.65) - 0.5;
  colour *= 1.0 + 0.9 * texture * detail;
  const double vessel = ridge_line(vessels_.fractal(u / 20.0, v / 20.0, 3, 0.45), 0.035);
  const double capillary = ridge_line(capillaries_.fractal(u / 9.0, v / 9.0, 2, 0.5), 0.05);
  const double dark = texture * std::min(1.0, 0.75 * vessel + 0.35 * capillary);
  colour += dark * (vessel_ - colour);
  for (int c = 0; c < 3; ++c) colour[c] = std::clamp(colour[c], 0.0, 1.0);
  return colour;
}

}  // namespace tistsl::stages
