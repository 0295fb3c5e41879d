// The procedural colour of the synthetic tissue, a function of material coordinates (mm): organ
// tones of the palette family (SynthOptions::palette) varying slowly, fine multi-octave detail, a
// network of dark vessels, and patches of low texture (smooth colour only, no detail, no vessels)
// where stereo and flow are ambiguous, covering about low_texture_fraction of what the camera sees.
//
// The finest detail is sized from the pixel footprint at the farthest depth (about 3 px per
// lattice cell there), so that one ray per pixel renders it without aliasing.
// Immutable after construction: all methods are thread-safe.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "stages/synth/procedural_noise.h"
#include "stages/synth/synth_options.h"

namespace tistsl::stages {

class TissueTexture {
 public:
  TissueTexture(const SynthOptions& options, uint64_t seed);

  // Reflectance (B, G, R), each in [0, 1], of the material point (u, v) in mm.
  cv::Vec3d albedo(const cv::Vec2d& material) const;

  // Slope (dX/du, dY/dv-like, dimensionless) of the tissue's wet micro-relief at the material
  // point: perturbs the normal of the specular term only, breaking highlights into specks.
  cv::Vec2d wet_slope(const cv::Vec2d& material) const;

  // In [0, 1]: 1 where the material point lies in a low-texture patch, 0 where fully textured.
  double flatness(const cv::Vec2d& material) const;

 private:
  double mask_value(const cv::Vec2d& material) const;

  double cell_mm_;         // lattice spacing of the finest detail, mm
  double flat_threshold_;  // mask noise below this is flat
  ValueNoise tone_, detail_, vessels_, capillaries_, mask_, wet_;
  cv::Vec3d light_, deep_, vessel_;  // the palette's colours, BGR
};

}  // namespace tistsl::stages
