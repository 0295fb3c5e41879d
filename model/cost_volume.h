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

// build_gwc_volume and the geometry's all-pairs correlation from one product, for inference:
// every group's correlation of each left pixel with every right pixel of its row is one
// [W,C/G] x [C/G,W] matrix product (float32, autocast off). The group-wise volume is its band
// x - d, in left's type (x < d stays 0); the all-pairs correlation is its sum over the groups.
// The per-disparity loop of build_gwc_volume took 48 products, means and copies per frame.
struct MatchingVolumes {
  torch::Tensor gwc;        // [B,groups,bins,H,W], as build_gwc_volume
  torch::Tensor all_pairs;  // [B,H,W1,W2] float32 (at least), the sum over all C channels
};
MatchingVolumes build_matching_volumes(const torch::Tensor& left, const torch::Tensor& right,
                                       int64_t bins, int64_t groups);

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
