#include "model/temporal_fusion.h"

#include <algorithm>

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

torch::Tensor ChannelAttentionImpl::gate(const torch::Tensor& average,
                                         const torch::Tensor& maximum) {
  const auto mlp = [this](const torch::Tensor& pooled) {
    return fc2->forward(fc1->forward(pooled).relu_());
  };
  return torch::sigmoid(mlp(average) + mlp(maximum));
}

torch::Tensor ChannelAttentionImpl::forward(const torch::Tensor& x) {
  return x * gate(x.mean({2, 3}, /*keepdim=*/true), x.amax({2, 3}, /*keepdim=*/true));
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

torch::Tensor TemporalFusionImpl::forward(const torch::Tensor& h, const torch::Tensor& h_other) {
  if (torch::GradMode::is_enabled() || h.size(0) != 1) {
    return conv_f->forward(cam->forward(torch::cat({h, h_other}, 1)));
  }
  // Pooling the concatenation pools each half; conv_f(x * g) = (W diag(g)) x.
  const auto pooled = [&h, &h_other](bool average) {
    const auto pool = [average](const torch::Tensor& x) {
      return average ? x.mean({2, 3}, /*keepdim=*/true) : x.amax({2, 3}, /*keepdim=*/true);
    };
    return torch::cat({pool(h), pool(h_other)}, 1);  // [1,2C,1,1]
  };
  const torch::Tensor gate = cam->gate(pooled(true), pooled(false)).view({1, -1, 1, 1});
  const torch::Tensor weight = conv_f->weight * gate.to(conv_f->weight.scalar_type());
  const std::vector<torch::Tensor> halves = weight.split(channels_, 1);
  return torch::conv2d(h, halves[0].contiguous(h.suggest_memory_format()), conv_f->bias)
      .add_(torch::conv2d(h_other, halves[1].contiguous(h_other.suggest_memory_format())));
}

}  // namespace tistsl::model
