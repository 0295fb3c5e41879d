// The matching feature network: timm's MobileNetV2 trunk plus an instance-norm U-Net decoder
// (official core/extractor.py `Feature`), with timm 0.5's module names.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/blocks.h"

namespace tistsl::model {

// timm `DepthwiseSeparableConv` (MobileNetV2's first block): dw3x3 + BN + ReLU6, pw1x1 + BN.
class DepthwiseSeparableImpl : public torch::nn::Module {
 public:
  DepthwiseSeparableImpl(int64_t in, int64_t out);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv2d conv_dw{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::Conv2d conv_pw{nullptr};
  torch::nn::BatchNorm2d bn2{nullptr};
};
TORCH_MODULE(DepthwiseSeparable);

// timm `InvertedResidual`: pw expand + BN + ReLU6, dw3x3 (stride) + BN + ReLU6, pw linear + BN;
// residual iff stride 1 and in == out.
class InvertedResidualImpl : public torch::nn::Module {
 public:
  InvertedResidualImpl(int64_t in, int64_t out, int64_t stride, int64_t expansion = 6);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv2d conv_pw{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::Conv2d conv_dw{nullptr};
  torch::nn::BatchNorm2d bn2{nullptr};
  torch::nn::Conv2d conv_pwl{nullptr};
  torch::nn::BatchNorm2d bn3{nullptr};

 private:
  bool residual_;
};
TORCH_MODULE(InvertedResidual);

// Multi-scale matching features of one image in [-1,1]:
// [B,3,H,W] -> {x4 [B,48,H/4], x8 [B,64,H/8], x16 [B,192,H/16], x32 [B,160,H/32]}.
class FeatureImpl : public torch::nn::Module {
 public:
  FeatureImpl();
  std::vector<torch::Tensor> forward(const torch::Tensor& image);

  torch::nn::Conv2d conv_stem{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::ModuleList block0{nullptr};  // timm blocks[0]     16 ch @1/2
  torch::nn::ModuleList block1{nullptr};  // timm blocks[1]     24 ch @1/4
  torch::nn::ModuleList block2{nullptr};  // timm blocks[2]     32 ch @1/8
  torch::nn::ModuleList block3{nullptr};  // timm blocks[3..4]  96 ch @1/16
  torch::nn::ModuleList block4{nullptr};  // timm blocks[5]    160 ch @1/32
  Conv2x deconv32_16{nullptr};
  Conv2x deconv16_8{nullptr};
  Conv2x deconv8_4{nullptr};
  BasicConv2d conv4{nullptr};

 private:
  void init_trunk_weights();
};
TORCH_MODULE(Feature);

// ReLU6, in place on a fresh activation.
torch::Tensor mobilenet_relu6_(torch::Tensor x);

}  // namespace tistsl::model
