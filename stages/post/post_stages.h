// Built-in post-process stages: depth from disparity, and the colour picture left | disparity |
// confidence that the vis/ outputs and the video show.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <utility>

#include "stages/stage.h"

namespace tistsl::stages {

// FrameResult.depth = f * B / disparity (geometry units, 0 = unknown) when the sequence has a
// rectified geometry; frames of an uncalibrated sequence pass unchanged. kParallel.
std::unique_ptr<PostProcessStage> create_depth_stage();

struct VisualisationOptions {
  float min_disparity = 0.0f;  // px, first colour of the map
  float max_disparity = 0.0f;  // px, last colour; min = max = 0: fixed from the first frame
};

// Throws std::invalid_argument unless the range is unset (both 0) or finite with max > min.
void validate(const VisualisationOptions& options);

// Side by side, CV_8UC3 BGR of height H: the left image, the disparity coloured over `range`
// (unknown black) and, when `confidence` is non-empty, the confidence in grey (0 black, 1 white).
// Throws std::invalid_argument when the sizes or types differ from the conventions.
cv::Mat compose_visualisation(const cv::Mat& left_bgr, const cv::Mat& disparity,
                              const cv::Mat& confidence, std::pair<float, float> range);

// FrameResult.vis = compose_visualisation(...). kSerial: without a given range, the first frame
// of the sequence fixes it (disparity_range), so one colour means one disparity in every frame.
std::unique_ptr<PostProcessStage> create_visualisation_stage(const VisualisationOptions& options);

}  // namespace tistsl::stages
