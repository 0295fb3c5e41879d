// 3D convolutions on oneDNN. LibTorch 1.13 sends most CPU 3D convolutions down its im2col path,
// about 20x slower than oneDNN; these functions call oneDNN directly on CPU float32 and fall back
// to LibTorch's own dispatch elsewhere (CUDA, other dtypes). Both are differentiable.
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

// Same result as torch::conv3d(input, weight, bias, stride, padding) (no dilation, groups 1).
torch::Tensor conv3d(const torch::Tensor& input, const torch::Tensor& weight,
                     const torch::Tensor& bias, int64_t stride, int64_t padding);

// Same result as torch::conv_transpose3d(input, weight, bias, 2, 1) with a 4x4x4 kernel, the
// only transposed 3D convolution IGEV uses: computed as one stride-1 convolution with 2x2x2
// kernels whose outputs are the 8 output phases, interleaved (no zero insertion; each phase
// computes one extra position per axis, ~10% more arithmetic at the hourglass's sizes). At
// inference the phase weights are derived once.
// input [B,I,D,H,W], weight [I,O,4,4,4], bias [O] or undefined -> [B,O,2D,2H,2W]
torch::Tensor conv_transpose3d_k4s2p1(const torch::Tensor& input, const torch::Tensor& weight,
                                      const torch::Tensor& bias = {});

// conv3d(input, weight, {}, 1, 1) for a [1,C,3,3,3] weight, squeezed to [B,D,H,W], in at least
// float32, for inference only (the IGEV classifier). oneDNN writes a one-output 3D convolution
// into a 16-channel blocked buffer and runs it at ~20 GFLOP/s. On the CPU, for float32 and bf16
// inputs, a direct loop over the output planes sums in float32; elsewhere (CUDA, double) the
// depth axis becomes the batch of one [C -> 3] 2D convolution, one output per depth tap, summed
// at their depth offsets.
torch::Tensor one_output_conv3d_3x3x3(const torch::Tensor& input, const torch::Tensor& weight);

// Whether the oneDNN path applies to this input.
bool uses_onednn(const torch::Tensor& input);

}  // namespace tistsl::model
