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

torch::Tensor ChannelAttentionImpl::forward(const torch::Tensor& x) {
  const auto mlp = [this](const torch::Tensor& pooled) {
    return fc2->forward(fc1->forward(pooled).relu_());
  };
  const torch::Tensor avg = x.mean({2, 3}, /*keepdim=*/true);  // [B,C,1,1]
  const torch::Tensor max = x.amax({2, 3}, /*keepdim=*/true);  // [B,C,1,1]
  return x * torch::sigmoid(mlp(avg) + mlp(max));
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
  return conv_f->forward(cam->forward(torch::cat({h, h_other}, 1)));
}

}  // namespace tistsl::model
