#include "stages/synth/synth_domain.h"

#include <stdexcept>

namespace tistsl::stages {

std::vector<std::string> synth_domain_names() { return {"source", "target"}; }

SynthOptions apply_synth_domain(const std::string& domain, SynthOptions base) {
  const SynthOptions clean;
  if (domain == "source") {
    base.palette = clean.palette;
    base.lighting = clean.lighting;
    base.highlight_strength = clean.highlight_strength;
    base.low_texture_fraction = clean.low_texture_fraction;
    base.light_motion_mm = clean.light_motion_mm;
    base.vignetting = clean.vignetting;
    base.noise_sigma = clean.noise_sigma;
    base.shot_noise = clean.shot_noise;
    base.exposure = clean.exposure;
    base.exposure_flicker = clean.exposure_flicker;
    base.white_balance_flicker = clean.white_balance_flicker;
    base.instruments = clean.instruments;
    base.instrument_radius_mm = clean.instrument_radius_mm;
    base.instrument_reflectance = clean.instrument_reflectance;
    base.smoke_density = clean.smoke_density;
    base.motion_blur = clean.motion_blur;
    return base;
  }
  if (domain == "target") {
    // Chosen so that one frame alone is ambiguous in ways that change from frame to frame
    // (noise, flicker, sliding highlights, smoke), while the tissue stays recognisable.
    base.palette = "liver";
    base.lighting = "warm";
    base.highlight_strength = 1.5;
    base.low_texture_fraction = 0.3;
    base.light_motion_mm = 3.0;
    base.vignetting = 0.35;
    base.noise_sigma = 3.0;
    base.shot_noise = 0.5;
    base.exposure = 1.0;
    base.exposure_flicker = 0.08;
    base.white_balance_flicker = 0.03;
    base.instruments = 2;
    base.instrument_radius_mm = 1.0;
    base.instrument_reflectance = 1.0;
    base.smoke_density = 0.25;
    base.motion_blur = 0.0;
    return base;
  }
  throw std::invalid_argument("synth domain must be source or target, got '" + domain + "'");
}

}  // namespace tistsl::stages
