// The parameters of the synthetic stereo video (stages/synth/), each with its default and unit.
//
// One SynthOptions value and its seed fix every pixel of every file the generator writes. The
// functions here are stateless and thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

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

  // Target-domain realism (stages/synth/README.md). The defaults give the clean video; none of
  // these changes the geometry, so the ground truth stays exact. Each draws from its own seeded
  // stream: switching one on leaves the tissue, its texture and the camera path as they were.
  std::string palette = "pink";        // tissue colours: pink | liver | pale
  std::string lighting = "white";      // light colour and ambient level: white | warm | cool
  double light_motion_mm = 0.0;        // the light's drift around the rig, mm: highlights slide
  double vignetting = 0.0;             // brightness lost in the image corners, 0..0.9
  double noise_sigma = 0.0;            // sensor read noise, grey levels (std), per view and frame
  double shot_noise = 0.0;             // signal-dependent noise: std = shot_noise * sqrt(grey)
  double exposure = 1.0;               // the sensor's mean gain on every frame, both views
  double exposure_flicker = 0.0;       // std of the frame's log exposure gain, both views
  double white_balance_flicker = 0.0;  // std of each view's per-channel log gain, per frame
  int instruments = 0;                 // rigid instrument shafts in front of the tissue, 0..4
  double instrument_radius_mm = 1.5;   // shaft radius, mm
  double instrument_reflectance = 1.0; // scale of the instruments' reflectance (metal, shaft)
  double smoke_density = 0.0;          // peak opacity of the drifting haze, 0..1
  double motion_blur = 0.0;            // shutter time, fraction of the frame interval, 0..1
  int blur_samples = 5;                // sub-frame renders averaged when motion_blur > 0, 2..16

  // Which frames carry disparity in a written video (stages/synth/synth_writer.h); rendering and
  // the in-memory sequence are not affected.
  int label_every = 1;       // disparity for frames t with t % label_every == 0; >= 1
  bool label_first = false;  // disparity for frame 0 only (overrides label_every)
};

// True when the written video holds frame t's disparity.
bool synth_frame_labelled(const SynthOptions& options, int t);

// The focal length used: focal_px, or (width / 2) / tan(fov_deg / 2) when focal_px is 0.
double synth_focal_px(const SynthOptions& options);

// Throws std::invalid_argument with one line naming the option and its rule, e.g.
// "synth option baseline_mm must be finite and in (0, min_depth_mm), got -1".
void validate_synth_options(const SynthOptions& options);

}  // namespace tistsl::stages
