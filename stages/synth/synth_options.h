// The parameters of the synthetic stereo video (stages/synth/), each with its default and unit.
//
// One SynthOptions value and its seed fix every pixel of every file the generator writes. The
// functions here are stateless and thread-safe.
#pragma once

#include <cstdint>
#include <string>

namespace tistsl::stages {

struct SynthOptions {
  int width = 320;                     // image width, px
  int height = 256;                    // image height, px
  int frames = 8;                      // number of frames
  uint64_t seed = 0;                   // fixes the surface, its texture and the camera path
  double baseline_mm = 4.0;            // distance between the two camera centres, mm
  double focal_px = 0.0;               // focal length, px; 0 = from fov_deg
  double fov_deg = 45.0;               // horizontal field of view, degrees (when focal_px = 0)
  double min_depth_mm = 40.0;          // the surface stays at world depths >= this, mm
  double max_depth_mm = 80.0;          // ... and <= this, mm
  double camera_speed_mm = 0.5;        // peak translation speed of the camera rig, mm per frame
  double camera_rotation_deg = 0.2;    // peak rotation speed of the camera rig, degrees per frame
  double deformation_mm = 1.0;         // amplitude of the tissue's breathing and sliding, mm
  double deformation_period = 40.0;    // period of the breathing, frames
  double highlight_strength = 1.0;     // peak specular intensity, 1 = white at mid depth; 0 = none
  double low_texture_fraction = 0.25;  // approximate share of the surface with flat texture, 0..1
};

// The focal length used: focal_px, or (width / 2) / tan(fov_deg / 2) when focal_px is 0.
double synth_focal_px(const SynthOptions& options);

// Throws std::invalid_argument with one line naming the option and its rule, e.g.
// "synth option baseline_mm must be finite and in (0, min_depth_mm), got -1".
void validate_synth_options(const SynthOptions& options);

}  // namespace tistsl::stages
