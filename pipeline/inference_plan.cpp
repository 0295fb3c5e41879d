#include "pipeline/inference_plan.h"

#include <stdexcept>

#include "pipeline/progress.h"

namespace tistsl::pipeline {

void validate(const InferencePlan& plan, bool calibrated) {
  if (plan.point_cloud && !calibrated) {
    throw std::invalid_argument(
        "--ply needs a calibrated input (calibration.yaml or --calibration) for the 3-D points");
  }
  if (plan.progress && plan.progress_out == nullptr) {
    throw std::invalid_argument("a progress report needs an output stream");
  }
}

InferenceStages assemble_stages(const StageRegistry& registry, const InferencePlan& plan,
                                bool calibrated) {
  validate(plan, calibrated);
  const stages::StageOptions& o = plan.options;
  InferenceStages s;
  for (const std::string& name : plan.transforms) {
    s.transforms.push_back({name, registry.create_transform(name, o)});
  }
  s.matcher = {plan.matcher, registry.create_matcher(plan.matcher, o)};
  const bool bidirectional = plan.mode == stages::InferenceMode::kBidirectional;
  if (bidirectional) {
    if (!s.matcher.stage->temporal()) {
      throw std::invalid_argument("--mode bidirectional needs a temporal matcher; '" +
                                  plan.matcher + "' matches frames independently (use tis)");
    }
    s.backward_matcher = {plan.matcher, registry.create_matcher(plan.matcher, o)};
  }
  for (const std::string& name : plan.post)
    s.post.push_back({name, registry.create_post_process(name, o)});
  if (calibrated) s.post.push_back({"depth", registry.create_post_process("depth", o)});
  if (plan.vis_frames || plan.video) {
    s.post.push_back({"colour", registry.create_post_process("colour", o)});
  }
  const auto sink = [&](const std::string& name) {
    s.sinks.push_back({name, registry.create_sink(name, o)});
  };
  sink("write_disparity");
  if (calibrated) sink("write_depth");
  if (bidirectional) sink("write_confidence");
  if (plan.vis_frames) sink("write_vis");
  if (plan.point_cloud) sink("write_pointcloud");
  if (plan.video) sink("write_video");
  if (plan.progress) {
    s.sinks.push_back(
        {"progress", create_progress_sink(*plan.progress_out, plan.progress_terminal)});
  }
  return s;
}

RunReport run_inference(stages::StereoSequence& source, InferenceStages& stages,
                        const InferencePlan& plan) {
  return plan.mode == stages::InferenceMode::kBidirectional
             ? run_bidirectional(source, stages, plan.graph)
             : run_online(source, stages, plan.graph);
}

}  // namespace tistsl::pipeline
