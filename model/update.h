// The recurrent update operator (official core/update.py `BasicMultiUpdateBlock`).
#pragma once

#include <torch/torch.h>

#include <array>
#include <vector>

namespace tistsl::model {

// Context injected into every GRU step, computed once per frame: [cz, cr, cq] per level.
using GruContext = std::array<torch::Tensor, 3>;

// 3x3 convolutional GRU with additive context: z = sigmoid(convz([h,x]) + cz),
// r = sigmoid(convr([h,x]) + cr), q = tanh(convq([r*h, x]) + cq), h' = (1-z) h + z q.
class ConvGRUImpl : public torch::nn::Module {
 public:
  ConvGRUImpl(int64_t hidden, int64_t input);
  torch::Tensor forward(const torch::Tensor& h, const GruContext& context,
                        const std::vector<torch::Tensor>& inputs);

  torch::nn::Conv2d convz{nullptr};
  torch::nn::Conv2d convr{nullptr};
  torch::nn::Conv2d convq{nullptr};
};
TORCH_MODULE(ConvGRU);

// Encodes the geometry lookup and the current disparity into 127 channels plus the raw
// disparity: [B,162,H,W], [B,1,H,W] -> [B,128,H,W].
class MotionEncoderImpl : public torch::nn::Module {
 public:
  explicit MotionEncoderImpl(int64_t geo_channels);
  torch::Tensor forward(const torch::Tensor& disp, const torch::Tensor& geo);

  torch::nn::Conv2d convc1{nullptr};
  torch::nn::Conv2d convc2{nullptr};
  torch::nn::Conv2d convd1{nullptr};
  torch::nn::Conv2d convd2{nullptr};
  torch::nn::Conv2d conv{nullptr};

 private:
  // relu(conv(cat(cor, dis))) with the disparity as its last channel, at inference.
  torch::Tensor motion_with_disparity(const torch::Tensor& cor, const torch::Tensor& dis,
                                      const torch::Tensor& disp);
};
TORCH_MODULE(MotionEncoder);

// conv3x3 -> ReLU -> conv3x3: the disparity delta at 1/4.
class DispHeadImpl : public torch::nn::Module {
 public:
  DispHeadImpl(int64_t input, int64_t hidden);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv2d conv1{nullptr};
  torch::nn::Conv2d conv2{nullptr};
};
TORCH_MODULE(DispHead);

struct UpdateOutput {
  torch::Tensor mask_features;  // [B,32,H/4,W/4], input of the convex upsampler (when asked)
  torch::Tensor delta_disp;     // [B,1,H/4,W/4], in 1/4 pixels
};

// One refinement iteration over the GRU levels, coarse to fine: gru16, gru08, then gru04 fed by
// the motion features. `net` holds the hidden states ([0] = 1/4, [1] = 1/8, [2] = 1/16) and is
// updated in place. The mask features only feed the upsampler, so an iteration whose output is
// not upsampled (inference, all but the last) skips them: `mask_features = false`.
class UpdateBlockImpl : public torch::nn::Module {
 public:
  UpdateBlockImpl(const std::vector<int64_t>& hidden_dims, int64_t levels, int64_t geo_channels);
  UpdateOutput forward(std::vector<torch::Tensor>& net, const std::vector<GruContext>& context,
                       const torch::Tensor& geo, const torch::Tensor& disp,
                       bool mask_features = true);

  MotionEncoder encoder{nullptr};
  ConvGRU gru04{nullptr};
  ConvGRU gru08{nullptr};
  ConvGRU gru16{nullptr};
  DispHead disp_head{nullptr};
  torch::nn::Sequential mask_feat_4{nullptr};

 private:
  int64_t levels_;
};
TORCH_MODULE(UpdateBlock);

// avg_pool2d(3, stride 2, padding 1), zero padding counted in the border averages.
torch::Tensor pool2x(const torch::Tensor& x);
// Bilinear resize of x to dest's spatial size with align_corners, computed in fp32.
torch::Tensor interp(const torch::Tensor& x, const torch::Tensor& dest);

}  // namespace tistsl::model
