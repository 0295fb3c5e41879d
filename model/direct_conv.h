// oneDNN's direct 2D convolution with the activation fused into it, for conv2d_relu at inference
// (conv2d.h). A ReLU as its own pass re-reads and re-writes the whole output: 0.1-0.15 ms for a
// [1,64,64,80] tensor on 2 cores, ~10 ms of a 256x320 frame in the GRU iterations alone. oneDNN
// applies it to the accumulators before it writes them, with the same bits (relu commutes with
// the rounding to bf16).
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

// max(conv2d(x, weight, bias), 0) on oneDNN's direct convolution, in x's type and LibTorch's
// output layout (channels-last where x or the weight suggests it), or an undefined tensor where it
// does not apply: a build without oneDNN's headers, gradients on, not on the CPU, groups other
// than 1, a type other than float32 or bf16, x and weight of different types, or no JIT kernel
// for the problem on this CPU (oneDNN's reference kernels are slower than the unfused pair).
torch::Tensor direct_conv2d_relu(const torch::Tensor& x, const torch::Tensor& weight,
                                 const torch::Tensor& bias, torch::IntArrayRef stride,
                                 torch::IntArrayRef padding, torch::IntArrayRef dilation);

}  // namespace tistsl::model
