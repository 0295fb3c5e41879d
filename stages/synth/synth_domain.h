// Named presets of the synthetic video, so that a source and a target domain differ in the way
// real endoscopy differs from clean renderings: "source" is the clean video (today's defaults),
// "target" adds a darker liver palette under warm light, a light that drifts off the rig, sensor
// noise, exposure and white-balance flicker, two instrument shafts and drifting smoke. The exact
// values are in stages/synth/README.md and in synth_domain.cpp; both presets keep the geometry,
// so the ground truth stays exact.
//
// Stateless, thread-safe.
#pragma once

#include <string>
#include <vector>

#include "stages/synth/synth_options.h"

namespace tistsl::stages {

// "source", "target".
std::vector<std::string> synth_domain_names();

// `base` with the preset's appearance options set (size, frames, seed, geometry, motion and the
// label options are left as they are). Throws std::invalid_argument naming the accepted domains.
SynthOptions apply_synth_domain(const std::string& domain, SynthOptions base = {});

}  // namespace tistsl::stages
