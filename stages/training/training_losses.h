// The loss terms of the three training stages as tensors (paper Eq. 6, 8-9, IGEV's sequence loss).
//
// ST-CFM here is the training-side tensor form (no gradient flows into it) of
// stages/matchers/st_cfm.h (which maps cv::Mat at inference and zeroes unknown pixels); here
// every pixel gets the formula. Stateless functions, thread-safe.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/loss.h"
#include "model/tis_stereo.h"

namespace tistsl::stages {

// W = 1 / (1 + exp(eps * (|D_f - D_b| - tau))) elementwise, as sigmoid(-eps * (|D_f - D_b| - tau))
// so that large disagreements give 0 instead of overflowing. eps in 1/px, tau in px. Any shape,
// same for both. Throws std::invalid_argument unless eps > 0 and tau >= 0 (both finite).
torch::Tensor st_cfm_weight(const torch::Tensor& forward, const torch::Tensor& backward, double eps,
                            double tau);

// sum over frames t of sequence_loss(student[t], target[t]) with every pixel valid (or, when
// `valid` is not empty, where valid[t] is 1) and, when `weights` is not empty, the per-pixel
// weight weights[t] (the V2V form); the targets are detached. The I2V video term (targets =
// teacher IP) and the V2V loss (targets = teacher FVP, weights = W). Throws
// std::invalid_argument when the frame counts differ.
torch::Tensor clip_distillation_loss(const std::vector<model::Prediction>& student,
                                     const std::vector<torch::Tensor>& targets,
                                     const std::vector<torch::Tensor>& weights,
                                     const model::SequenceLossOptions& options = {},
                                     const std::vector<torch::Tensor>& valid = {});

// sum over frames t of sequence_loss(student[t], gt[t], valid[t]) for clips of ground truth
// gt, valid [T,B,1,H,W]: a frame without a valid pixel adds 0. The keyframe-clip term
// (TrainerOptions::keyframe_clips). Throws std::invalid_argument when the frame counts differ.
torch::Tensor clip_ground_truth_loss(const std::vector<model::Prediction>& student,
                                     const torch::Tensor& gt, const torch::Tensor& valid,
                                     const model::SequenceLossOptions& options = {});

// Mean |prediction - gt| over pixels with valid >= 0.5 and |gt| < max_disp, px (no gradient);
// 0 when there is none.
double mean_end_point_error(const torch::Tensor& prediction, const torch::Tensor& gt,
                            const torch::Tensor& valid, double max_disp = 192);

}  // namespace tistsl::stages
