// JSON views of run reports and geometry for run.json and `tistsl bench --json`.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

#include "pipeline/inference_graph.h"
#include "stages/geometry/depth.h"

namespace tistsl::pipeline {

// {"frames", "seconds", "fps", "max_in_flight", "stages": [{"name", "kind", "calls",
// "median_s", "p90_s", "total_s"}]}.
nlohmann::json report_json(const RunReport& report);

// {"focal_px", "baseline", "units", "K": rectified 3x3 camera matrix (from Q), "Q": 4x4 rows},
// or null without a geometry.
nlohmann::json geometry_json(const std::optional<stages::StereoGeometry>& geometry);

}  // namespace tistsl::pipeline
