#include "model/temporal_fusion.h"

#include <algorithm>

#include "model/fusion_kernels.h"

namespace tistsl::model {

namespace nn = torch::nn;

ChannelAttentionImpl::ChannelAttentionImpl(int64_t channels, int64_t reduction) {
  const int64_t hidden = std::max<int64_t>(1, channels / reduction);
  fc1 = register_module("fc1", nn::Conv2d(nn::Conv2dOptions(channels, hidden, 1)));
  fc2 = register_module("fc2", nn::Conv2d(nn::Conv2dOptions(hidden, channels, 1)));
  torch::NoGradGuard no_grad;
  fc2->weight.zero_();
  fc2->bias.zero_();
}

torch::Tensor ChannelAttentionImpl::gate(const torch::Tensor& pooled) {
  const auto dense = [](const nn::Conv2d& fc) { return fc->weight.flatten(1).t(); };
  const torch::Tensor hidden = torch::addmm(fc1->bias, pooled, dense(fc1)).relu_();
  const torch::Tensor logits = torch::addmm(fc2->bias, hidden, dense(fc2));
  return torch::sigmoid(logits[0] + logits[1]);
}

torch::Tensor ChannelAttentionImpl::forward(const torch::Tensor& x) {
  const auto mlp = [this](const torch::Tensor& pooled) {
    return fc2->forward(fc1->forward(pooled).relu_());
  };
  const torch::Tensor average = x.mean({2, 3}, /*keepdim=*/true);
  const torch::Tensor maximum = x.amax({2, 3}, /*keepdim=*/true);
  return x * torch::sigmoid(mlp(average) + mlp(maximum));
}

TemporalFusionImpl::TemporalFusionImpl(int64_t channels, int64_t reduction) : channels_(channels) {
  cam = register_module("cam", ChannelAttention(2 * channels, reduction));
  conv_f = register_module("conv_f", nn::Conv2d(nn::Conv2dOptions(2 * channels, channels, 1)));
  reset_to_identity();
}

void TemporalFusionImpl::reset_to_identity() {
  torch::NoGradGuard no_grad;
  cam->fc2->weight.zero_();
  cam->fc2->bias.zero_();
  conv_f->weight.zero_();
  conv_f->bias.zero_();
  // weight [C, 2C, 1, 1]: output channel c reads input channel c (the h_t half) with weight 2.
  const torch::Tensor diagonal = torch::arange(channels_);
  conv_f->weight.index_put_({diagonal, diagonal, 0, 0}, 2.0);
}

torch::Tensor TemporalFusionImpl::forward(const torch::Tensor& h, const torch::Tensor& h_other,
                                          const torch::Tensor& other_pooled,
                                          torch::Tensor* pooled) {
  if (torch::GradMode::is_enabled() || h.size(0) != 1) {
    if (pooled != nullptr) *pooled = torch::Tensor();
    return conv_f->forward(cam->forward(torch::cat({h, h_other}, 1)));
  }
  // Pooling the concatenation pools each half; conv_f(x * g) = (W diag(g)) x.
  const torch::Tensor own = channel_statistics(h);
  const torch::Tensor other = other_pooled.defined() ? other_pooled : channel_statistics(h_other);
  const torch::ScalarType type = cam->fc1->weight.scalar_type();
  const torch::Tensor gate =
      cam->gate(torch::cat({own.to(type), other.to(type)}, 1)).view({1, -1, 1, 1});
  const torch::Tensor weight = conv_f->weight * gate.to(conv_f->weight.scalar_type());
  torch::Tensor out = paired_conv1x1(h, h_other, weight, conv_f->bias, pooled);
  if (out.defined()) return out;
  // bf16 under autocast, or double: LibTorch's convolutions of the two halves.
  const std::vector<torch::Tensor> halves = weight.split(channels_, 1);
  out = torch::conv2d(h, halves[0].contiguous(h.suggest_memory_format()), conv_f->bias);
  const torch::Tensor from_other =
      torch::conv2d(h_other, halves[1].contiguous(h_other.suggest_memory_format()));
  if (pooled == nullptr) return out.add_(from_other);
  *pooled = add_and_pool(out, from_other);
  return out;
}

}  // namespace tistsl::model
