// The network matcher stage around a model the caller already holds (tests, training tools).
#pragma once

#include <memory>
#include <string>

#include "model/tis_stereo.h"
#include "stages/matchers/network_matcher.h"

namespace tistsl::stages {

// Uses `network` as it is (its weights, device and mode are the caller's; the stage calls
// eval()); options.weights, random_weights and preset are ignored. `summary` is the stage's
// summary() line.
std::unique_ptr<MatcherStage> create_network_matcher(model::TisStereo network,
                                                     const NetworkMatcherOptions& options,
                                                     const std::string& summary = "");

}  // namespace tistsl::stages
