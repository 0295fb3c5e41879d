// The spatio-temporal confidence filtering mechanism (ST-CFM, paper Sec. III-C): the agreement of
// the forward (FVP) and backward (BVP) predictions of one frame as a soft weight
//   W = 1 / (1 + exp(eps * (|D_f - D_b| - tau))).
// Stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>

#include "stages/stage.h"

namespace tistsl::stages {

struct StCfmOptions {
  double eps = 10.0;  // 1/px, sharpness of the transition (paper: 10)
  double tau = 1.0;   // px, disagreement at which W = 0.5 (paper: 1)
};

// Throws std::invalid_argument unless eps is finite and > 0 and tau finite and >= 0.
void validate(const StCfmOptions& options);

// Keys "stcfm.eps" and "stcfm.tau"; absent keys keep the paper's values. Validates the result.
StCfmOptions st_cfm_options_from(const StageOptions& options);

// Two CV_32FC1 disparity maps (px) of one size -> CV_32FC1 W in [0, 1]. Pixels unknown in either
// map (<= 0 or not finite) get W = 0. Throws std::invalid_argument for other types or sizes.
cv::Mat st_cfm_confidence(const cv::Mat& forward, const cv::Mat& backward,
                          const StCfmOptions& options = {});

}  // namespace tistsl::stages
