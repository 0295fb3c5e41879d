// The group-wise correlation volume, its 3D hourglass regulariser and the soft-argmin
// initial disparity (official core/submodule.py and the `hourglass` of core/igev_stereo.py).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/blocks.h"

namespace tistsl::model {

// Group-wise correlation: the mean of left * right over each group of C/groups channels, for
// every disparity d (left x matches right x - d). Entries with x < d stay 0.
// [B,C,H,W] x2 -> [B,groups,bins,H,W]
torch::Tensor build_gwc_volume(const torch::Tensor& left, const torch::Tensor& right, int64_t bins,
                               int64_t groups);

// Expected disparity of a distribution over bins 0..D-1: [B,D,H,W] -> [B,1,H,W], in bins.
torch::Tensor disparity_regression(const torch::Tensor& probability);

// Official `hourglass(8)`: three stride-2 3D stages gated by image features at 1/8, 1/16, 1/32,
// two upsampling stages with skip aggregation, and a last transposed convolution back to 1/4
// (no norm, no activation). Its output is the geometry encoding volume.
class HourglassImpl : public torch::nn::Module {
 public:
  explicit HourglassImpl(int64_t channels);
  // [B,8,D,H/4,W/4] and features {x4, x8, x16, x32} -> [B,8,D,H/4,W/4]
  torch::Tensor forward(const torch::Tensor& volume, const std::vector<torch::Tensor>& features);

  torch::nn::Sequential conv1{nullptr};
  torch::nn::Sequential conv2{nullptr};
  torch::nn::Sequential conv3{nullptr};
  BasicConv3d conv3_up{nullptr};
  BasicConv3d conv2_up{nullptr};
  BasicConv3d conv1_up{nullptr};
  torch::nn::Sequential agg_0{nullptr};
  torch::nn::Sequential agg_1{nullptr};
  FeatureAtt feature_att_8{nullptr};
  FeatureAtt feature_att_16{nullptr};
  FeatureAtt feature_att_32{nullptr};
  FeatureAtt feature_att_up_16{nullptr};
  FeatureAtt feature_att_up_8{nullptr};
};
TORCH_MODULE(Hourglass);

}  // namespace tistsl::model
