// Convolution building blocks of IGEV-Stereo (official core/submodule.py and extractor.py).
#pragma once

#include <torch/torch.h>

#include "model/sync_batch_norm.h"

namespace tistsl::model {

// Geometry of one convolution; `deconv` makes it a transposed convolution.
struct ConvSpec {
  int64_t in = 0;
  int64_t out = 0;
  int64_t kernel = 3;
  int64_t stride = 1;
  int64_t padding = 1;
  bool deconv = false;
};

enum class Norm { kBatch, kInstance };

// Official `BasicConv` (kBatch) and `BasicConv_IN` (kInstance) in 2D: convolution without bias,
// the norm, then LeakyReLU(0.01) when `relu`. The batch variant always owns a BatchNorm2d named
// `bn`, as the official module does. Instance norm has no affine parameters and no statistics.
class BasicConv2dImpl : public torch::nn::Module {
 public:
  BasicConv2dImpl(const ConvSpec& spec, Norm norm, bool relu = true);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv2d conv{nullptr};             // registered as "conv" unless spec.deconv
  torch::nn::ConvTranspose2d conv_t{nullptr};  // registered as "conv" when spec.deconv
  torch::nn::BatchNorm2d bn{nullptr};          // kBatch only

 private:
  bool relu_;
};
TORCH_MODULE(BasicConv2d);

// Official `BasicConv(is_3d=True)`: Conv3d or ConvTranspose3d without bias, BatchNorm3d (always
// created, applied when `use_bn`), LeakyReLU(0.01) when `relu`. The convolution runs on oneDNN
// on the CPU (model/conv3d.h); transposed ones must be kernel 4, stride 2, padding 1.
class BasicConv3dImpl : public torch::nn::Module {
 public:
  BasicConv3dImpl(const ConvSpec& spec, bool use_bn = true, bool relu = true);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv3d conv{nullptr};             // registered as "conv" unless spec.deconv
  torch::nn::ConvTranspose3d conv_t{nullptr};  // registered as "conv" when spec.deconv
  torch::nn::BatchNorm3d bn{nullptr};
  // Set (model/sync_batch_norm.h) in data-parallel training: the batch statistics of `bn` in
  // training mode then span every rank.
  CrossRankSum cross_rank_sum;

 private:
  bool use_bn_;
  bool relu_;
  int64_t stride_;
  int64_t padding_;
};
TORCH_MODULE(BasicConv3d);

// Official `Conv2x` / `Conv2x_IN` (2D, concat, keep_concat): a stride-2 (transposed) convolution,
// nearest resize to the skip's size when they differ, concatenation with the skip, and a 3x3
// convolution on the 2*out channels. Output: 2*out channels at the skip's resolution.
class Conv2xImpl : public torch::nn::Module {
 public:
  Conv2xImpl(int64_t in, int64_t out, bool deconv, Norm norm);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& skip);

  BasicConv2d conv1{nullptr};
  BasicConv2d conv2{nullptr};
};
TORCH_MODULE(Conv2x);

// Official `FeatureAtt`: a per-pixel, per-channel sigmoid gate computed from 2D features and
// broadcast over the disparity axis of a cost volume.
class FeatureAttImpl : public torch::nn::Module {
 public:
  FeatureAttImpl(int64_t volume_channels, int64_t feature_channels);
  // [B,C,D,H,W] volume, [B,F,H,W] features -> [B,C,D,H,W]
  torch::Tensor forward(const torch::Tensor& volume, const torch::Tensor& features);

  torch::nn::Sequential feat_att{nullptr};
};
TORCH_MODULE(FeatureAtt);

// RAFT-style residual block with batch norm (the context encoder's). The official block also
// registers its downsample norm as `norm3`; that alias exists only in weight files (see weights.h).
class ResidualBlockImpl : public torch::nn::Module {
 public:
  ResidualBlockImpl(int64_t in, int64_t planes, int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv2d conv1{nullptr};
  torch::nn::Conv2d conv2{nullptr};
  torch::nn::BatchNorm2d norm1{nullptr};
  torch::nn::BatchNorm2d norm2{nullptr};
  torch::nn::Sequential downsample{nullptr};  // 1x1 conv + batch norm, only when the shape changes
};
TORCH_MODULE(ResidualBlock);

// bn(conv(x)) for a BatchNorm2d in eval mode (inference, or training with the official frozen
// BatchNorm2d): without gradients, one convolution with the normalisation folded into its weight
// and bias (w * g / sqrt(v + eps), b' = beta + (b - mean) * g / sqrt(v + eps)), which saves a pass
// over the activations; otherwise the two layers as they are, so training is unchanged.
torch::Tensor conv_batch_norm(torch::nn::Conv2dImpl& conv, torch::nn::BatchNorm2dImpl& bn,
                              const torch::Tensor& x);
// relu(bn(conv(x))), the ReLU fused into the folded convolution where conv2d_relu can.
torch::Tensor conv_batch_norm_relu(torch::nn::Conv2dImpl& conv, torch::nn::BatchNorm2dImpl& bn,
                                   const torch::Tensor& x);

// bn(conv_t(x)) for a 4x4, stride-2 transposed convolution, folded the same way at inference into
// the direct convolution that transposed_forward runs.
torch::Tensor transposed_batch_norm(torch::nn::ConvTranspose2dImpl& conv,
                                    torch::nn::BatchNorm2dImpl& bn, const torch::Tensor& x);

// LeakyReLU with the official default slope, in place on a fresh activation.
torch::Tensor basic_leaky_relu_(torch::Tensor x);
// Instance norm without affine parameters or running statistics (PyTorch's InstanceNorm2d default).
torch::Tensor instance_norm(const torch::Tensor& x);

}  // namespace tistsl::model
