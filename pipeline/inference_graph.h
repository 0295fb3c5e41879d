// The inference graphs (ARCHITECTURE.md section 5) on oneTBB flow graphs:
//
//   online:   source -> limit -> transform -> order -> matcher (FVP) -> order -> post -> write
//             -> order -> ordered sinks -> limit
//   offline:  source -> limit -> transform -> order -> window(T) +-> forward (FVP)  --+
//   (bidirectional)                                              +-> backward (BVP) --+->
//   join(window)
//             -> ST-CFM -> order -> post -> write -> order -> ordered sinks -> limit
//
// A limiter bounds the frames between the source and the last sink. Sequencers restore frame
// order before every serial stage: serial stages (a temporal matcher, a temporal filter, the
// video) see frames in index order; parallel stages run concurrently in any order. The first
// exception thrown by any stage cancels the graph (its task_group_context) and is rethrown by
// run_*() unchanged, after the running stages have returned; finish() is then not called.
// Threading: run_* blocks the caller; nodes run on oneTBB's arena, whose size the process-wide
// ThreadBudget caps. One run at a time per set of stages.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/run_report.h"
#include "stages/matchers/st_cfm.h"
#include "stages/stage.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::pipeline {

template <typename T>
struct NamedStage {
  std::string name;  // the registry name, used in timings
  std::unique_ptr<T> stage;
};

struct InferenceStages {
  std::vector<NamedStage<stages::FrameTransformStage>> transforms;  // applied in order
  NamedStage<stages::MatcherStage> matcher;                // online; the forward branch offline
  NamedStage<stages::MatcherStage> backward_matcher;       // offline only: a second instance
  std::vector<NamedStage<stages::PostProcessStage>> post;  // applied in order
  std::vector<NamedStage<stages::SinkStage>> sinks;        // parallel ones first, then serial
};

struct GraphOptions {
  std::size_t max_in_flight = 4;  // frames between source and last sink, >= 1 (offline: >= window)
  std::size_t window = 4;         // offline: frames per window T (paper: 4), >= 1
  stages::StCfmOptions st_cfm;    // offline: confidence W from the two branches
};

// Run every frame of `source` through `stages`. Throws std::invalid_argument for a missing
// matcher or bad options (before anything runs), else whatever a stage threw.
RunReport run_online(stages::StereoSequence& source, InferenceStages& stages,
                     const GraphOptions& options);

// Windows of `options.window` consecutive frames (the last one may be shorter): the matcher runs
// each window forwards and the backward_matcher, after reset(), backwards, concurrently; the
// result carries the forward disparity and the ST-CFM confidence of the two. Throws as
// run_online, and std::invalid_argument without a backward matcher or with
// max_in_flight < window.
RunReport run_bidirectional(stages::StereoSequence& source, InferenceStages& stages,
                            const GraphOptions& options);

}  // namespace tistsl::pipeline
