// The context network `cnet` (official `MultiBasicEncoder`, batch norm, downsample 2).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/blocks.h"

namespace tistsl::model {

// Raw hidden and context features per GRU level, before tanh / relu.
struct ContextFeatures {
  std::vector<torch::Tensor> hidden;   // [0] 1/4, [1] 1/8, [2] 1/16
  std::vector<torch::Tensor> context;  // same levels
};

// Runs on the left image in [-1,1]; a full-resolution 7x7 stem, residual stages down to 1/16,
// and two heads (hidden, context) per level. `dims` are the official hidden_dims
// (index 0 = 1/16, 2 = 1/4).
class ContextEncoderImpl : public torch::nn::Module {
 public:
  explicit ContextEncoderImpl(const std::vector<int64_t>& dims);
  // [B,3,H,W] -> features at the first `levels` GRU levels (1..3).
  ContextFeatures forward(const torch::Tensor& image, int64_t levels);

  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d norm1{nullptr};
  torch::nn::Sequential layer1{nullptr};
  torch::nn::Sequential layer2{nullptr};
  torch::nn::Sequential layer3{nullptr};
  torch::nn::Sequential layer4{nullptr};
  torch::nn::Sequential layer5{nullptr};
  torch::nn::ModuleList outputs04{nullptr};  // [hidden, context] heads at 1/4
  torch::nn::ModuleList outputs08{nullptr};
  torch::nn::ModuleList outputs16{nullptr};

 private:
  void init_weights();
};
TORCH_MODULE(ContextEncoder);

}  // namespace tistsl::model
