// The 4x4, stride 2, padding 1 transposed 2D convolution IGEV uses (feature decoder, upsampling
// heads), computed as one direct 3x3 convolution with four output phases and a pixel shuffle.
// LibTorch 1.13 runs CPU transposed 2D convolutions on its slow path (im2col with a zeroed
// column buffer, ~5x slower than oneDNN); the direct convolution runs on oneDNN, in the input's
// layout.
#pragma once

#include <torch/torch.h>

#include "model/conv2d.h"

namespace tistsl::model {

// The name under which conv_transpose2d_k4s2p1 records itself (ATen's RecordFunction): its
// direct convolution computes 9 taps per phase of which 4 are the transposed convolution's, so
// an arithmetic count scales the convolutions inside it by 4/9 (stages/network/op_profiler.cpp).
inline constexpr char kPhasedTransposeScope[] = "tistsl::conv_transpose2d_k4s2p1";

// Same result as torch::conv_transpose2d(input, weight, bias, 2, 1):
// input [B,I,H,W], weight [I,O,4,4], bias [O] or undefined -> [B,O,2H,2W].
torch::Tensor conv_transpose2d_k4s2p1(const torch::Tensor& input, const torch::Tensor& weight,
                                      const torch::Tensor& bias);

// The direct convolution's [4O,I,3,3] weight in `format` (and [4O] bias) of a [I,O,4,4] weight,
// and the forward that runs it: conv_transpose2d_k4s2p1 is the two in a row.
ConvWeights phased_weights(const torch::Tensor& weight, const torch::Tensor& bias,
                           torch::MemoryFormat format);
torch::Tensor phased_forward(const torch::Tensor& input, const ConvWeights& phased);

// phased_forward with the phased weight derived once per input layout from `sources`
// (derived_weights): `transposed` gives the [I,O,4,4] weight and bias to phase, a layer's own or
// with a batch norm folded in; `purpose` tells those apart.
torch::Tensor cached_phased_forward(const torch::Tensor& input, const char* purpose,
                                    const std::vector<torch::Tensor>& sources,
                                    const std::function<ConvWeights()>& transposed);

// Whether transposed_forward takes the phases for this layer and input.
bool runs_as_phases(const torch::nn::ConvTranspose2dImpl& layer, const torch::Tensor& input);

// A layer's forward through conv_transpose2d_k4s2p1 where that is faster and no gradient is
// needed (the CPU, inference), its own forward elsewhere (training keeps the official operator).
torch::Tensor transposed_forward(torch::nn::ConvTranspose2dImpl& layer, const torch::Tensor& input);

}  // namespace tistsl::model
