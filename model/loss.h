// IGEV's sequence loss (official train_stereo.py `sequence_loss`), optionally confidence-weighted.
#pragma once

#include <torch/torch.h>

#include "model/tis_stereo.h"

namespace tistsl::model {

struct SequenceLossOptions {
  double gamma = 0.9;     // per-iteration decay before IGEV's 15/(N-1) adjustment
  double max_disp = 192;  // pixels; ground truth at or above it is ignored
};

// smooth_l1(init, gt) + sum_i w_i * |pred_i - gt| with w_i = (gamma^(15/(N-1)))^(N-1-i), each term
// a mean over pixels with valid >= 0.5 and |gt| < max_disp. With `weight` ([N,1,H,W], e.g. the
// ST-CFM confidence), every term becomes sum(weight * error) / count over the same pixels.
// `prediction` must hold training outputs. Returns a 0-d tensor; 0 when no pixel is valid.
torch::Tensor sequence_loss(const Prediction& prediction, const torch::Tensor& gt,
                            const torch::Tensor& valid, const SequenceLossOptions& options = {},
                            const torch::Tensor& weight = {});

// The weight of iteration i of n (0-based): 1 for the last, 0.9^15 for the first when n > 1.
double iteration_weight(int64_t i, int64_t n, double gamma = 0.9);

}  // namespace tistsl::model
