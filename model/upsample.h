// Convex x4 upsampling of a 1/4-resolution disparity (official `context_upsample`).
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

// Each full-resolution pixel takes the convex combination, with its 9 weights, of the 3x3
// neighbourhood (zero padded) of its parent 1/4 pixel (y/4, x/4). The caller multiplies the
// disparity by 4 first. disp [B,1,h,w], weights [B,9,4h,4w] (softmaxed) -> [B,1,4h,4w]
torch::Tensor context_upsample(const torch::Tensor& disp, const torch::Tensor& weights);

}  // namespace tistsl::model
