#include "model/feature.h"

#include <cmath>

namespace tistsl::model {

namespace nn = torch::nn;

namespace {

nn::Conv2d conv1x1(int64_t in, int64_t out) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, 1).bias(false));
}

nn::Conv2d depthwise3x3(int64_t channels, int64_t stride) {
  return nn::Conv2d(nn::Conv2dOptions(channels, channels, 3)
                        .stride(stride)
                        .padding(1)
                        .groups(channels)
                        .bias(false));
}

// One timm stage: `count` inverted residuals, the first with `stride`.
nn::ModuleList stage(int64_t in, int64_t out, int64_t count, int64_t stride) {
  nn::ModuleList blocks;
  for (int64_t i = 0; i < count; ++i) {
    blocks->push_back(InvertedResidual(i == 0 ? in : out, out, i == 0 ? stride : 1));
  }
  return blocks;
}

// A trunk block: timm stages in a list (a one-argument ModuleList constructor would copy).
nn::ModuleList stages(std::initializer_list<nn::ModuleList> parts) {
  nn::ModuleList list;
  for (const auto& part : parts) list->push_back(part);
  return list;
}

// blocks[stage][block], as timm nests them; block0 holds the depthwise-separable block.
torch::Tensor run_blocks(nn::ModuleList& stages, torch::Tensor x) {
  for (const auto& stage : *stages) {
    for (const auto& block : *stage->as<nn::ModuleList>()) {
      if (auto* inverted = block->as<InvertedResidual>()) {
        x = inverted->forward(x);
      } else {
        x = block->as<DepthwiseSeparable>()->forward(x);
      }
    }
  }
  return x;
}

}  // namespace

torch::Tensor mobilenet_relu6_(torch::Tensor x) { return torch::hardtanh_(x, 0.0, 6.0); }

DepthwiseSeparableImpl::DepthwiseSeparableImpl(int64_t in, int64_t out) {
  conv_dw = register_module("conv_dw", depthwise3x3(in, 1));
  bn1 = register_module("bn1", nn::BatchNorm2d(in));
  conv_pw = register_module("conv_pw", conv1x1(in, out));
  bn2 = register_module("bn2", nn::BatchNorm2d(out));
}

torch::Tensor DepthwiseSeparableImpl::forward(const torch::Tensor& x) {
  const torch::Tensor y = mobilenet_relu6_(conv_batch_norm(*conv_dw, *bn1, x));
  return conv_batch_norm(*conv_pw, *bn2, y);
}

InvertedResidualImpl::InvertedResidualImpl(int64_t in, int64_t out, int64_t stride,
                                           int64_t expansion)
    : residual_(stride == 1 && in == out) {
  const int64_t mid = in * expansion;
  conv_pw = register_module("conv_pw", conv1x1(in, mid));
  bn1 = register_module("bn1", nn::BatchNorm2d(mid));
  conv_dw = register_module("conv_dw", depthwise3x3(mid, stride));
  bn2 = register_module("bn2", nn::BatchNorm2d(mid));
  conv_pwl = register_module("conv_pwl", conv1x1(mid, out));
  bn3 = register_module("bn3", nn::BatchNorm2d(out));
}

torch::Tensor InvertedResidualImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = mobilenet_relu6_(conv_batch_norm(*conv_pw, *bn1, x));
  y = mobilenet_relu6_(conv_batch_norm(*conv_dw, *bn2, y));
  y = conv_batch_norm(*conv_pwl, *bn3, y);
  return residual_ ? y + x : y;
}

FeatureImpl::FeatureImpl() {
  conv_stem = register_module(
      "conv_stem", nn::Conv2d(nn::Conv2dOptions(3, 32, 3).stride(2).padding(1).bias(false)));
  bn1 = register_module("bn1", nn::BatchNorm2d(32));
  nn::ModuleList first_stage;
  first_stage->push_back(DepthwiseSeparable(32, 16));
  block0 = register_module("block0", stages({first_stage}));
  block1 = register_module("block1", stages({stage(16, 24, 2, 2)}));
  block2 = register_module("block2", stages({stage(24, 32, 3, 2)}));
  block3 = register_module("block3", stages({stage(32, 64, 4, 2), stage(64, 96, 3, 1)}));
  block4 = register_module("block4", stages({stage(96, 160, 3, 2)}));
  deconv32_16 = register_module("deconv32_16", Conv2x(160, 96, true, Norm::kInstance));
  deconv16_8 = register_module("deconv16_8", Conv2x(96 * 2, 32, true, Norm::kInstance));
  deconv8_4 = register_module("deconv8_4", Conv2x(32 * 2, 24, true, Norm::kInstance));
  conv4 = register_module("conv4", BasicConv2d(ConvSpec{24 * 2, 24 * 2, 3, 1, 1}, Norm::kInstance));
  init_trunk_weights();
}

// timm's random initialisation for MobileNetV2 ("goog"): conv ~ N(0, sqrt(2 / fan_out)) with
// fan_out = k*k*out/groups; BN weight 1, bias 0. The official code would load ImageNet weights
// instead, which cannot be fetched here; a converted checkpoint overwrites all of this.
void FeatureImpl::init_trunk_weights() {
  torch::NoGradGuard no_grad;
  const std::vector<std::shared_ptr<nn::Module>> trunk{conv_stem.ptr(), block0.ptr(), block1.ptr(),
                                                       block2.ptr(),    block3.ptr(), block4.ptr()};
  for (const auto& child : trunk) {
    for (auto& module : child->modules(/*include_self=*/true)) {
      if (auto* conv = module->as<nn::Conv2d>()) {
        const auto& options = conv->options;
        const int64_t fan_out = options.kernel_size()->at(0) * options.kernel_size()->at(1) *
                                options.out_channels() / options.groups();
        conv->weight.normal_(0.0, std::sqrt(2.0 / static_cast<double>(fan_out)));
      }
    }
  }
}

std::vector<torch::Tensor> FeatureImpl::forward(const torch::Tensor& image) {
  const torch::Tensor stem = mobilenet_relu6_(conv_batch_norm(*conv_stem, *bn1, image));
  const torch::Tensor x2 = run_blocks(block0, stem);
  const torch::Tensor x4 = run_blocks(block1, x2);
  const torch::Tensor x8 = run_blocks(block2, x4);
  const torch::Tensor x16 = run_blocks(block3, x8);
  const torch::Tensor x32 = run_blocks(block4, x16);
  const torch::Tensor y16 = deconv32_16->forward(x32, x16);
  const torch::Tensor y8 = deconv16_8->forward(y16, x8);
  const torch::Tensor y4 = conv4->forward(deconv8_4->forward(y8, x4));
  return {y4, y8, y16, x32};
}

}  // namespace tistsl::model
