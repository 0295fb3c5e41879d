#include "model/update.h"

#include <vector>

#include "model/conv2d.h"
#include "model/precision.h"

namespace tistsl::model {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

namespace {

nn::Conv2d make_conv(int64_t in, int64_t out, int64_t kernel) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).padding(kernel / 2));
}

// conv(x) for a 3x3, padding-1 convolution with one output channel, without gradients: oneDNN
// runs that shape at ~20 GFLOP/s (a tenth of its rate with many outputs), so the 9 taps are one
// [C -> 9] 1x1 product, summed over their 3x3 shifts in fp32. out(y,x) = sum over (i,j) of
// w[:,i,j] . x(y+i-1, x+j-1) = sum of tap (i,j), padded by 1, read at (y+i, x+j).
torch::Tensor one_output_conv3x3(nn::Conv2dImpl& conv, const torch::Tensor& x) {
  TORCH_CHECK(conv.weight.size(0) == 1 && conv.weight.size(2) == 3 && conv.weight.size(3) == 3,
              "one_output_conv3x3 needs a [1,C,3,3] weight, got ", conv.weight.sizes());
  const int64_t h = x.size(2), w = x.size(3);
  // [1,C,3,3] -> [9,C,1,1], tap k = 3i + j
  const torch::Tensor taps_weight = conv.weight[0].permute({1, 2, 0}).reshape({9, -1, 1, 1});
  const torch::Tensor taps = at_least_float32(
      torch::conv2d(x, taps_weight.contiguous(conv.weight.suggest_memory_format())));
  const torch::Tensor padded = torch::constant_pad_nd(taps, {1, 1, 1, 1});
  torch::Tensor out =
      conv.bias.defined()
          ? conv.bias.to(taps.scalar_type()).view({1, 1, 1, 1}).expand({x.size(0), 1, h, w}).clone()
          : torch::zeros({x.size(0), 1, h, w}, taps.options());
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t j = 0; j < 3; ++j) {
      out.add_(padded.narrow(1, 3 * i + j, 1).narrow(2, i, h).narrow(3, j, w));
    }
  }
  return out;
}

// tanh(x) = 2 sigmoid(2x) - 1, in place, for inference: LibTorch 1.13's CPU tanh runs at a
// fifth of its sigmoid's rate (0.46 against 0.08 ms on a [1,64,64,80] float32 state), and the
// four passes together take a third of the time. Differs from tanh by float rounding (about
// 1e-7 in float32; bf16's sigmoid rounding, 2^-9, is of the same order as its tanh's).
torch::Tensor tanh_by_sigmoid_(torch::Tensor& x) {
  if (!x.is_cpu()) return x.tanh_();
  return x.mul_(2).sigmoid_().mul_(2).sub_(1);
}

// A one-channel tensor is contiguous in both layouts, and torch::cat then falls back to NCHW for
// the whole result: give it channels-last strides (same memory) when its partner has them.
torch::Tensor in_layout_of(const torch::Tensor& x, const torch::Tensor& like) {
  if (x.size(1) != 1 || !x.is_contiguous() ||
      like.suggest_memory_format() != torch::MemoryFormat::ChannelsLast) {
    return x;
  }
  return x.as_strided(x.sizes(), {x.stride(0), 1, x.size(3), 1});
}

// torch::cat({a, b}, 1) without a copy where b lies right after a in memory with a's strides,
// as neighbouring chunks of one tensor do (the context's cz and cr), in either layout.
torch::Tensor adjacent_channels(const torch::Tensor& a, const torch::Tensor& b) {
  const bool adjacent = a.sizes() == b.sizes() && a.strides() == b.strides() &&
                        a.dtype() == b.dtype() && a.storage().is_alias_of(b.storage()) &&
                        b.storage_offset() == a.storage_offset() + a.size(1) * a.stride(1);
  if (!adjacent) return torch::cat({a, b}, 1);
  std::vector<int64_t> sizes = a.sizes().vec();
  sizes[1] *= 2;
  return a.as_strided(sizes, a.strides(), a.storage_offset());
}

// relu(convd1(disp)) (one input channel, 7x7). At inference under CPU autocast it stays in
// float32, as its input is: oneDNN's bf16 kernels run that shape at ~90 GFLOP/s against ~235 in
// float32 (4.3 against 1.6 ms of a 256x320 frame). The next convolution takes its output in bf16.
torch::Tensor disparity_features(nn::Conv2dImpl& convd1, const torch::Tensor& disp) {
  if (torch::GradMode::is_enabled() || !disp.is_cpu() || !at::autocast::is_cpu_enabled() ||
      disp.scalar_type() != torch::kFloat32) {
    return conv2d_relu(convd1, disp);
  }
  // Excluding autocast's dispatch keys also turns at::autocast::is_cpu_enabled() off, so
  // conv2d_relu takes its float32 path.
  const c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::autocast_dispatch_keyset);
  return conv2d_relu(convd1, disp);
}

}  // namespace

torch::Tensor pool2x(const torch::Tensor& x) {
  return F::avg_pool2d(x, F::AvgPool2dFuncOptions(3).stride(2).padding(1));
}

torch::Tensor interp(const torch::Tensor& x, const torch::Tensor& dest) {
  const torch::Tensor resized = F::interpolate(
      at_least_float32(x), F::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{dest.size(2), dest.size(3)})
                               .mode(torch::kBilinear)
                               .align_corners(true));
  return resized.to(x.scalar_type());
}

ConvGRUImpl::ConvGRUImpl(int64_t hidden, int64_t input) {
  convz = register_module("convz", make_conv(hidden + input, hidden, 3));
  convr = register_module("convr", make_conv(hidden + input, hidden, 3));
  convq = register_module("convq", make_conv(hidden + input, hidden, 3));
}

torch::Tensor ConvGRUImpl::forward(const torch::Tensor& h, const GruContext& context,
                                   const std::vector<torch::Tensor>& inputs) {
  // The state is fp32 under autocast; its copies inside the concatenations need not be.
  const torch::ScalarType type = convolution_type(h);
  std::vector<torch::Tensor> parts{h.to(type)};
  for (const torch::Tensor& input : inputs) parts.push_back(input.to(type));
  const torch::Tensor hx = torch::cat(parts, 1);
  const bool training = torch::GradMode::is_enabled();
  torch::Tensor z, r, rhx;
  if (training) {
    z = conv2d(*convz, hx).add_(context[0]).sigmoid_();
    r = conv2d(*convr, hx).add_(context[1]).sigmoid_();
    parts[0] = (r * h).to(type);
    rhx = torch::cat(parts, 1);
  } else {
    // Inference: z and r from one convolution with both weights, one pass over hx for twice the
    // outputs (the narrow GRUs of the small preset run at a lower rate per output), and one add
    // and sigmoid over both.
    const ConvWeights zr = derived_weights(
        "z and r stacked", {convz->weight, convz->bias, convr->weight, convr->bias}, [&] {
          return ConvWeights{torch::cat({convz->weight, convr->weight}, 0)
                                 .contiguous(convz->weight.suggest_memory_format()),
                             torch::cat({convz->bias, convr->bias})};
        });
    const torch::Tensor gates = conv2d(hx, zr.weight, zr.bias, {1, 1}, {1, 1}, {1, 1}, 1)
                                    .add_(adjacent_channels(context[0], context[1]))
                                    .sigmoid_();
    z = gates.narrow(1, 0, h.size(1));
    r = gates.narrow(1, h.size(1), h.size(1));
    // hx is done with, and only its state channels change, so r h is written over them instead
    // of concatenating all the inputs again. The same numbers where the state is already in the
    // convolution type (float32, or bf16 video and IP states).
    rhx = hx;
    rhx.narrow(1, 0, h.size(1)).mul_(r);
  }
  torch::Tensor q = conv2d(*convq, rhx).add_(context[2]);
  q = training ? q.tanh_() : tanh_by_sigmoid_(q);
  // (1 - z) h + z q in the state's type, as one fused lerp (addcmul on a fresh q - h was ~10x
  // slower on the CPU).
  return torch::lerp(h, q.to(h.scalar_type()), z.to(h.scalar_type()));
}

MotionEncoderImpl::MotionEncoderImpl(int64_t geo_channels) {
  convc1 = register_module("convc1", make_conv(geo_channels, 64, 1));
  convc2 = register_module("convc2", make_conv(64, 64, 3));
  convd1 = register_module("convd1", make_conv(1, 64, 7));
  convd2 = register_module("convd2", make_conv(64, 64, 3));
  conv = register_module("conv", make_conv(64 + 64, 128 - 1, 3));
}

torch::Tensor MotionEncoderImpl::forward(const torch::Tensor& disp, const torch::Tensor& geo) {
  const torch::Tensor cor = conv2d_relu(*convc2, conv2d_relu(*convc1, geo));
  // One-channel input and weight leave the layout open; this one follows the geometry's.
  const torch::Tensor disp_in = in_layout_of(disp, cor);
  const torch::Tensor dis = conv2d_relu(*convd2, disparity_features(*convd1, disp_in));
  if (!torch::GradMode::is_enabled()) return motion_with_disparity(cor, dis, disp_in);
  const torch::Tensor out = conv->forward(torch::cat({cor, dis}, 1)).relu_();
  // The motion features only enter the GRU's convolutions, so the raw disparity may take their
  // type (bf16 under autocast) instead of promoting all 128 channels to fp32.
  return torch::cat({out, disp_in.to(convolution_type(disp))}, 1);
}

torch::Tensor MotionEncoderImpl::motion_with_disparity(const torch::Tensor& cor,
                                                      const torch::Tensor& dis,
                                                      const torch::Tensor& disp) {
  // Inference: the 127-output convolution padded to 128 outputs (a zero filter and bias) runs at
  // the vector units' full rate, ~10% faster, and its spare channel takes the disparity in place
  // of the concatenation below. relu(0) = 0 is overwritten, so the result is the same.
  const ConvWeights padded =
      derived_weights("one output more", {conv->weight, conv->bias}, [&] {
        const torch::Tensor weight = torch::constant_pad_nd(conv->weight, {0, 0, 0, 0, 0, 0, 0, 1});
        return ConvWeights{weight.contiguous(conv->weight.suggest_memory_format()),
                           torch::constant_pad_nd(conv->bias, {0, 1})};
      });
  torch::Tensor out =
      conv2d_relu(torch::cat({cor, dis}, 1), padded.weight, padded.bias, {1, 1}, {1, 1}, {1, 1}, 1);
  out.narrow(1, out.size(1) - 1, 1).copy_(disp);
  return out;
}

DispHeadImpl::DispHeadImpl(int64_t input, int64_t hidden) {
  conv1 = register_module("conv1", make_conv(input, hidden, 3));
  conv2 = register_module("conv2", make_conv(hidden, 1, 3));
}

torch::Tensor DispHeadImpl::forward(const torch::Tensor& x) {
  const torch::Tensor hidden = conv2d_relu(*conv1, x);
  if (torch::GradMode::is_enabled()) return conv2->forward(hidden);
  return one_output_conv3x3(*conv2, hidden);
}

UpdateBlockImpl::UpdateBlockImpl(const std::vector<int64_t>& dims, int64_t levels,
                                 int64_t geo_channels)
    : levels_(levels) {
  constexpr int64_t kMotionChannels = 128;
  encoder = register_module("encoder", MotionEncoder(geo_channels));
  gru04 = register_module("gru04", ConvGRU(dims[2], kMotionChannels + dims[1] * (levels > 1)));
  gru08 = register_module("gru08", ConvGRU(dims[1], dims[0] * (levels == 3) + dims[2]));
  gru16 = register_module("gru16", ConvGRU(dims[0], dims[1]));
  disp_head = register_module("disp_head", DispHead(dims[2], 256));
  mask_feat_4 =
      register_module("mask_feat_4", nn::Sequential(make_conv(dims[2], 32, 3), nn::ReLU()));
}

UpdateOutput UpdateBlockImpl::forward(std::vector<torch::Tensor>& net,
                                      const std::vector<GruContext>& context,
                                      const torch::Tensor& geo, const torch::Tensor& disp,
                                      bool mask_features) {
  // Order matters: each level reads the already-updated coarser state and the previous finer one.
  if (levels_ == 3) {
    net[2] = gru16->forward(net[2], context[2], {pool2x(net[1])});
    net[1] = gru08->forward(net[1], context[1], {pool2x(net[0]), interp(net[2], net[1])});
  } else if (levels_ == 2) {
    net[1] = gru08->forward(net[1], context[1], {pool2x(net[0])});
  }
  const torch::Tensor motion = encoder->forward(disp, geo);
  if (levels_ > 1) {
    net[0] = gru04->forward(net[0], context[0], {motion, interp(net[1], net[0])});
  } else {
    net[0] = gru04->forward(net[0], context[0], {motion});
  }
  return {mask_features ? mask_feat_4->forward(net[0]) : torch::Tensor(),
          disp_head->forward(net[0])};
}

}  // namespace tistsl::model
