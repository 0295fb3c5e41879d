// 2D convolutions at inference. The 3x3, stride-1 convolutions carry most of IGEV's arithmetic
// (the GRUs, the motion encoder, the heads, the feature decoder). In float32 on the CPU they run
// on oneDNN's Winograd F(4x4,3x3) kernels, 1.4-2.5x faster than LibTorch's direct oneDNN
// convolution on this project's machine (docs/speed.md, "Fifth round"), at float32 accuracy
// (relative differences ~2e-6). Everywhere else (gradients, autocast, CUDA, other shapes, a
// build without the oneDNN headers) they are LibTorch's own convolution, so training is unchanged.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace tistsl::model {

// The name under which the Winograd convolution records itself (ATen's RecordFunction), with
// aten::mkldnn_convolution's inputs (input, weight, bias, padding, stride, dilation, groups), so
// that the profiler counts its direct-convolution arithmetic (stages/network/op_profiler.cpp).
inline constexpr char kWinogradScope[] = "tistsl::winograd_conv2d";

// layer.forward(x), on the Winograd kernels where they apply. The layer's weight is transformed
// once and kept until the weight changes (its version counter) or is freed.
torch::Tensor conv2d(torch::nn::Conv2dImpl& layer, const torch::Tensor& x);

// torch::conv2d(x, weight, bias, stride, padding, dilation, groups) with zero padding, on the
// Winograd kernels where they apply, the weight transformed once as above: a weight made anew
// per call is transformed on every call (derived_weights below keeps it).
torch::Tensor conv2d(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                     torch::IntArrayRef stride, torch::IntArrayRef padding,
                     torch::IntArrayRef dilation, int64_t groups);

// The name under which the fused direct convolution and ReLU (model/direct_conv.h) records
// itself, with the same inputs as the Winograd one.
inline constexpr char kDirectReluScope[] = "tistsl::conv2d_relu";

// conv2d(...).relu_() with the ReLU applied as the convolution writes its output, where the CPU
// path at inference allows: a post-op of the Winograd kernel in float32, oneDNN's direct
// convolution elsewhere (bf16 under autocast, other kernel sizes). The same result; one pass
// over the output fewer (a ReLU of its own took ~0.85 ms of a small-preset GRU iteration).
torch::Tensor conv2d_relu(torch::nn::Conv2dImpl& layer, const torch::Tensor& x);
torch::Tensor conv2d_relu(const torch::Tensor& x, const torch::Tensor& weight,
                          const torch::Tensor& bias, torch::IntArrayRef stride,
                          torch::IntArrayRef padding, torch::IntArrayRef dilation,
                          int64_t groups);

// A convolution's weight and bias (undefined: none).
struct ConvWeights {
  torch::Tensor weight;
  torch::Tensor bias;
};

// Weights derived from a layer's tensors at inference (batch norm folded in, an output padded):
// derive() runs without gradients on the first call and again only when one of `sources` has
// been freed or changed (its version counter or storage), so conv2d then finds the derived
// weight already transformed. `purpose` tells apart derivations from the same first source.
ConvWeights derived_weights(const char* purpose, const std::vector<torch::Tensor>& sources,
                            const std::function<ConvWeights()>& derive);

// Whether conv2d takes the Winograd kernels for this input and [O,I,kh,kw] weight (stride 1,
// padding 1, dilation 1, groups 1): a float32 CPU input with grad mode and autocast off, a 3x3
// kernel, enough arithmetic to pay for the layout changes, and a Winograd kernel in oneDNN for
// this CPU. False in a build without oneDNN's headers.
bool winograd_applies(const torch::Tensor& x, const torch::Tensor& weight,
                      torch::IntArrayRef stride, torch::IntArrayRef padding,
                      torch::IntArrayRef dilation, int64_t groups);

// While alive, conv2d and conv2d_relu on this thread take LibTorch's convolution only: for passes whose weights
// change before they are used again, such as the EMA teacher in training. Transforming its weights
// for the Winograd kernels on every step (~8 ms per MB of weight) cost more than the pass saved
// (four training tests took 3-6x as long). A guard, not a rule on how often a weight changes: a
// rule would switch kernels within a run, and a resumed run would compute other bits than the
// uninterrupted one.
class NoWinogradGuard {
 public:
  NoWinogradGuard();
  ~NoWinogradGuard();
  NoWinogradGuard(const NoWinogradGuard&) = delete;
  NoWinogradGuard& operator=(const NoWinogradGuard&) = delete;

 private:
  bool previous_;
};

// The output rows per band of conv2d's Winograd path for a 3x3, stride-1, padding-1 convolution:
// the height where the whole image fits in 32 MiB of extra memory (blocked copies, scratchpad),
// fewer where it does not (bands with one halo row on each inner side), 0 where the Winograd
// kernels do not apply.
int64_t winograd_band_rows(const torch::Tensor& x, const torch::Tensor& weight);

}  // namespace tistsl::model
