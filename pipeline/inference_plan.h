// What one inference run is made of, by stage name, and how it becomes stages and a graph.
// Shared by `tistsl infer` and `tistsl bench`.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "pipeline/inference_graph.h"
#include "pipeline/stage_registry.h"
#include "stages/matchers/inference_mode.h"
#include "stages/stage.h"

namespace tistsl::pipeline {

struct InferencePlan {
  std::string matcher = "sgbm";  // registry name of the matcher
  stages::InferenceMode mode = stages::InferenceMode::kForward;
  std::vector<std::string> transforms;  // frame transforms, in order
  std::vector<std::string> post;        // extra post-processes, before depth and colour
  bool vis_frames = true;               // vis/NAME.png
  bool video = true;                    // vis/video.mp4
  bool point_cloud = false;             // pointcloud/NAME.ply (calibrated input only)
  bool progress = false;                // a progress sink on `progress_out`
  bool progress_terminal = false;
  std::ostream* progress_out = nullptr;
  stages::StageOptions options;  // what the factories read ("out", "iters", ...)
  GraphOptions graph;
};

// Throws std::invalid_argument naming the rule for a point cloud without calibration.
void validate(const InferencePlan& plan, bool calibrated);

// Creates every stage of `plan` from `registry` for a sequence that is (or is not) `calibrated`:
// transforms; the matcher (two instances in bidirectional mode, which must be temporal());
// post = plan.post, depth (calibrated), colour (when pictures are written); sinks =
// write_disparity, write_depth (calibrated), write_confidence (bidirectional), write_vis,
// write_pointcloud, write_video, progress as the plan says. Throws as validate and the factories.
InferenceStages assemble_stages(const StageRegistry& registry, const InferencePlan& plan,
                                bool calibrated);

// run_online or run_bidirectional by plan.mode.
RunReport run_inference(stages::StereoSequence& source, InferenceStages& stages,
                        const InferencePlan& plan);

}  // namespace tistsl::pipeline
