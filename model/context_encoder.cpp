#include "model/context_encoder.h"

#include <utility>

namespace tistsl::model {

namespace nn = torch::nn;

namespace {

nn::Sequential residual_stage(int64_t in, int64_t out, int64_t stride) {
  return nn::Sequential(ResidualBlock(in, out, stride), ResidualBlock(out, out, 1));
}

// stage->forward(x) block by block, so that each block's input is freed as soon as the next
// block has its output: the Sequential's caller would hold the stage's input to the end (at full
// resolution, 335 MB at 1024x1280 in float32).
torch::Tensor run_stage(nn::Sequential& stage, torch::Tensor x) {
  for (const auto& block : stage->children()) x = block->as<ResidualBlockImpl>()->forward(x);
  return x;
}

nn::Conv2d head_conv(int64_t out) { return nn::Conv2d(nn::Conv2dOptions(128, out, 3).padding(1)); }

nn::ModuleList residual_heads(int64_t out) {
  nn::ModuleList heads;
  for (int k = 0; k < 2; ++k) {
    heads->push_back(nn::Sequential(ResidualBlock(128, 128, 1), head_conv(out)));
  }
  return heads;
}

// Heads at 1/4 and 1/8 are Sequential(residual block, conv); at 1/16 a bare conv.
torch::Tensor run_head(nn::ModuleList& heads, size_t index, const torch::Tensor& x) {
  if (auto* sequential = heads[index]->as<nn::Sequential>()) return sequential->forward(x);
  return heads[index]->as<nn::Conv2d>()->forward(x);
}

}  // namespace

ContextEncoderImpl::ContextEncoderImpl(const std::vector<int64_t>& dims) {
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(3, 64, 7).stride(1).padding(3)));
  norm1 = register_module("norm1", nn::BatchNorm2d(64));
  layer1 = register_module("layer1", residual_stage(64, 64, 1));
  layer2 = register_module("layer2", residual_stage(64, 96, 2));
  layer3 = register_module("layer3", residual_stage(96, 128, 2));
  layer4 = register_module("layer4", residual_stage(128, 128, 2));
  layer5 = register_module("layer5", residual_stage(128, 128, 2));
  outputs04 = register_module("outputs04", residual_heads(dims[2]));
  outputs08 = register_module("outputs08", residual_heads(dims[1]));
  outputs16 = register_module("outputs16", nn::ModuleList(head_conv(dims[0]), head_conv(dims[0])));
  init_weights();
}

// The official encoder's explicit initialisation: kaiming normal (fan_out, relu) convolutions,
// unit-weight zero-bias norms.
void ContextEncoderImpl::init_weights() {
  torch::NoGradGuard no_grad;
  for (auto& module : modules(/*include_self=*/false)) {
    if (auto* conv = module->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* norm = module->as<nn::BatchNorm2d>()) {
      norm->weight.fill_(1.0);
      norm->bias.zero_();
    }
  }
}

ContextFeatures ContextEncoderImpl::forward(const torch::Tensor& image, int64_t levels) {
  torch::Tensor x = conv_batch_norm_relu(*conv1, *norm1, image);
  x = run_stage(layer3, run_stage(layer2, run_stage(layer1, std::move(x))));
  ContextFeatures out;
  const auto run_heads = [&out](nn::ModuleList& heads, const torch::Tensor& input) {
    out.hidden.push_back(run_head(heads, 0, input));
    out.context.push_back(run_head(heads, 1, input));
  };
  run_heads(outputs04, x);
  if (levels == 1) return out;
  const torch::Tensor y = run_stage(layer4, x);
  run_heads(outputs08, y);
  if (levels == 2) return out;
  run_heads(outputs16, run_stage(layer5, y));
  return out;
}

}  // namespace tistsl::model
