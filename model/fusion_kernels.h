// The temporal fusion's inference kernels (temporal_fusion.cpp): each channel's mean and max over
// the pixels of one sample, the pooled statistics of its channel attention, in one read of the
// tensor or in the pass that finishes it; and conv_f over the two states as two matrix products
// into one output. The fusion runs 3 levels x 12 iterations a frame, and LibTorch's mean, amax,
// convolution and add cost it ~0.15 ms a call beyond the arithmetic.
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

// x [1,C,H,W] -> [2,C]: row 0 the means, row 1 the maxima. float32 for a float32 or bf16 x that is
// dense channels-last or NCHW on the CPU (one pass, sums in float32 over blocks of pixels and in
// double across them); LibTorch's mean and amax, in x's type, otherwise.
torch::Tensor channel_statistics(const torch::Tensor& x);

// sum += addend in place (the same bits as LibTorch's add_), and returns the statistics of the
// result as channel_statistics does, from the same pass.
torch::Tensor add_and_pool(torch::Tensor& sum, const torch::Tensor& addend);

// The name each half of paired_conv1x1 records itself under, with aten::mkldnn_convolution's
// inputs for the convolution it replaces (stages/network/op_profiler.cpp counts it).
inline constexpr char kPairedConv1x1Scope[] = "tistsl::paired_conv1x1";

// conv2d(cat({h, other}, 1), weight, bias) for a 1x1 weight [C, 2C, 1, 1], without the
// concatenation: h times the weight's first half and other times its second, accumulated into one
// output by oneDNN's sgemm, and the bias added in the pass that pools the result into *pooled
// (where given). For float32 h and other [1,C,H,W] of one dense layout on the CPU with autocast
// off; an undefined tensor otherwise, or where the build has no oneDNN headers.
torch::Tensor paired_conv1x1(const torch::Tensor& h, const torch::Tensor& other,
                             const torch::Tensor& weight, const torch::Tensor& bias,
                             torch::Tensor* pooled);

}  // namespace tistsl::model
