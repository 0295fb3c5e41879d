// The full-frame teacher (AugmentOptions::full_frame_teacher): the teacher predicts each clip
// frame whole, and its prediction is cut to the student's crop here, the way crop_disparity cuts
// ground truth, so that pseudo labels and ground truth of a crop share one geometry.
//
// Stateless functions, thread-safe.
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "stages/training/augmentation.h"

namespace tistsl::stages {

// [N,1,H,W] disparity of the whole frame -> [N,1,height,width]: the crop of `draw` (the affine
// map of crop_image: bilinear, pixel centres, edges replicated) with the values multiplied by
// its horizontal scale. Any floating dtype and device. Throws std::invalid_argument for another
// shape or a non-positive size.
torch::Tensor crop_prediction(const torch::Tensor& disparity, const SpatialDraw& draw,
                              int64_t height, int64_t width);

// [N,1,h,w] disparity of a crop -> [N,1,h,w]: 1 where the pixel's match, u - d, lies inside the
// crop's right view (u - d >= 0), else 0. A teacher that saw the whole frame labels the crop's
// left band with matches the student's right crop does not hold; the video loss leaves them out
// (the first sixth-pilot run, without this mask, lost EPE: data/weights/README.md).
torch::Tensor visible_in_crop(const torch::Tensor& disparity);

}  // namespace tistsl::stages
