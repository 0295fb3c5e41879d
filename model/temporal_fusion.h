// Temporal fusion of GRU hidden states across neighbouring frames (paper Eq. 4-5).
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

// CBAM channel attention: spatial average and max pooling, a shared two-layer MLP (1x1 convs
// with bias, reduction r), their sum, a sigmoid gate per channel. The MLP's last layer starts at
// zero, so the gate starts at 0.5 everywhere.
class ChannelAttentionImpl : public torch::nn::Module {
 public:
  ChannelAttentionImpl(int64_t channels, int64_t reduction);
  torch::Tensor forward(const torch::Tensor& x);  // [B,C,H,W] -> [B,C,H,W]
  // The gate alone, for one sample, from its pooled statistics as the rows of [2,C] (average,
  // max) -> [C]: the MLP as two matrix products, not four convolutions of one pixel (8 against
  // 16 us for 256 channels). For the folded fusion at inference.
  torch::Tensor gate(const torch::Tensor& pooled);

  torch::nn::Conv2d fc1{nullptr};
  torch::nn::Conv2d fc2{nullptr};
};
TORCH_MODULE(ChannelAttention);

// h_t <- conv_f(cam(cat(h_t, h_other))): `h_other` is the state the neighbouring frame fed into
// its own GRU at the same iteration. conv_f is a 1x1 convolution from 2C to C, initialised to
// 2 * identity on the h_t half and zero on the h_other half: with the 0.5 gate of a fresh `cam`,
// a new fusion module returns h_t exactly, so a pretrained image model is unchanged.
// Without gradients and for one sample, the gate is folded into conv_f's weights and the two
// halves convolved apart: the same sum without the concatenation and the gated copy.
class TemporalFusionImpl : public torch::nn::Module {
 public:
  TemporalFusionImpl(int64_t channels, int64_t reduction);
  // At inference `other_pooled` may carry channel_statistics(h_other) (fusion_kernels.h),
  // kept by the frame that made h_other while it was in cache: a neighbour's state is a frame old
  // and comes from memory, which its pooling then waited on. Where `pooled` is given it receives
  // the result's statistics for the next frame (undefined where gradients are on or the batch is
  // larger than 1), from the pass that adds the two halves.
  torch::Tensor forward(const torch::Tensor& h, const torch::Tensor& h_other,
                        const torch::Tensor& other_pooled = {}, torch::Tensor* pooled = nullptr);

  // Restores the identity initialisation described above.
  void reset_to_identity();

  ChannelAttention cam{nullptr};
  torch::nn::Conv2d conv_f{nullptr};

 private:
  int64_t channels_;
};
TORCH_MODULE(TemporalFusion);

}  // namespace tistsl::model
