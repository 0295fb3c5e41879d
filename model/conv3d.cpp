#include "model/conv3d.h"

#include <ATen/ops/mkldnn_convolution.h>
#include <ATen/record_function.h>
#include <c10/core/impl/LocalDispatchKeySet.h>

#include <algorithm>

#include "model/conv2d.h"
#include "model/precision.h"
#include "model/vector_clones.h"

namespace tistsl::model {

bool uses_onednn(const torch::Tensor& input) {
  return input.device().is_cpu() && input.scalar_type() == torch::kFloat32 &&
         at::globalContext().userEnabledMkldnn();
}

torch::Tensor conv3d(const torch::Tensor& input, const torch::Tensor& weight,
                     const torch::Tensor& bias, int64_t stride, int64_t padding) {
  if (!uses_onednn(input)) {
    return torch::conv3d(input, weight, bias, stride, padding);
  }
  return at::mkldnn_convolution(input.contiguous(), weight.contiguous(),
                                bias.defined() ? c10::optional<at::Tensor>(bias) : c10::nullopt,
                                {padding, padding, padding}, {stride, stride, stride}, {1, 1, 1},
                                1);
}

namespace {

// out[y, x] += sum over (i, j, k) of tap[9i + 3j + k] padded[i, y + j, x + k], for y < h,
// x < width, where padded holds three consecutive input planes with a zero border,
// 3 x (h + 2) x (width + 2): all 27 taps in one pass, so each output is loaded and stored once.
// (Two output rows per pass, sharing the loaded input rows, stopped GCC vectorising: 5x slower.)
TISTSL_VECTOR_CLONES
void add_volume_taps(const float* __restrict padded, const float* __restrict tap, int64_t h,
                     int64_t width, float* __restrict out) {
  const int64_t stride = width + 2, plane = (h + 2) * stride;
  for (int64_t y = 0; y < h; ++y) {
    float* __restrict row = out + y * width;
    const float* __restrict rows[9];
    for (int64_t i = 0; i < 3; ++i) {
      for (int64_t j = 0; j < 3; ++j) rows[3 * i + j] = padded + i * plane + (y + j) * stride;
    }
    for (int64_t x = 0; x < width; ++x) {
      float sum = row[x];
      for (int64_t r = 0; r < 9; ++r) {
        sum += tap[3 * r] * rows[r][x] + tap[3 * r + 1] * rows[r][x + 1] +
               tap[3 * r + 2] * rows[r][x + 2];
      }
      row[x] = sum;
    }
  }
}

// The CPU float32 / bf16 case of one_output_conv3d_3x3x3: out[z] = sum over channels c of the
// taps w[c] applied to input planes z - 1, z, z + 1. padded is the input in float32 with a zero
// border of one plane, row and column, [B,C,D+2,H+2,W+2].
void one_output_planes(const torch::Tensor& padded, const torch::Tensor& taps,
                       torch::Tensor& out) {
  const int64_t c = padded.size(1), d = out.size(1), h = out.size(2), w = out.size(3);
  const int64_t plane_size = (h + 2) * (w + 2);
  const float* in = padded.data_ptr<float>();
  const float* tap = taps.data_ptr<float>();
  float* result = out.data_ptr<float>();
  at::parallel_for(0, out.size(0) * d, 1, [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      const int64_t batch = p / d, z = p % d;
      float* plane_out = result + p * h * w;
      std::fill(plane_out, plane_out + h * w, 0.0f);
      for (int64_t ch = 0; ch < c; ++ch) {
        // padded plane z is input plane z - 1
        add_volume_taps(in + ((batch * c + ch) * (d + 2) + z) * plane_size, tap + ch * 27, h, w,
                        plane_out);
      }
    }
  });
}

}  // namespace

torch::Tensor one_output_conv3d_3x3x3(const torch::Tensor& input, const torch::Tensor& weight) {
  TORCH_CHECK(weight.dim() == 5 && weight.size(0) == 1 && weight.size(2) == 3 &&
                  weight.size(3) == 3 && weight.size(4) == 3,
              "one_output_conv3d_3x3x3 needs a [1,C,3,3,3] weight, got ", weight.sizes());
  TORCH_CHECK(input.dim() == 5 && input.size(1) == weight.size(1),
              "one_output_conv3d_3x3x3 needs a [B,", weight.size(1), ",D,H,W] input, got ",
              input.sizes());
  RECORD_FUNCTION("tistsl::one_output_conv3d_3x3x3", std::vector<c10::IValue>({input}));
  const int64_t b = input.size(0), c = input.size(1), d = input.size(2), h = input.size(3),
                w = input.size(4);
  const torch::ScalarType type = input.scalar_type();
  if (input.is_cpu() && (type == torch::kFloat32 || type == torch::kBFloat16)) {
    // With 8 input channels and one output, oneDNN's 2D and 3D convolutions both ran below
    // 50 GFLOP/s (15 in bf16: 7 ms of a 256x320 frame); a direct loop over the planes, summed
    // in float32 with float32 taps.
    torch::Tensor padded =
        torch::zeros({b, c, d + 2, h + 2, w + 2}, input.options().dtype(torch::kFloat32));
    padded.narrow(2, 1, d).narrow(3, 1, h).narrow(4, 1, w).copy_(input);
    const torch::Tensor taps = weight[0].to(torch::kFloat32).contiguous();  // [C,3,3,3]
    torch::Tensor out = torch::empty({b, d, h, w}, padded.options());
    one_output_planes(padded, taps, out);
    return out;
  }
  // conv3d on a float32 CPU input bypasses autocast (the oneDNN call above); so does this.
  const c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::autocast_dispatch_keyset);
  // [B,C,D,H,W] -> [B*D,C,H,W]; [1,C,3,3,3] -> [3,C,3,3], output k = the weight's depth tap k
  const torch::Tensor planes = input.transpose(1, 2).reshape({b * d, c, h, w});
  const torch::Tensor taps_weight = weight[0].transpose(0, 1).to(type).contiguous();
  const torch::Tensor taps =
      at_least_float32(torch::conv2d(planes, taps_weight, {}, 1, 1)).view({b, d, 3, h, w});
  // out[z] = tap 0 of plane z-1 + tap 1 of plane z + tap 2 of plane z+1 (zero outside)
  torch::Tensor out = taps.select(2, 1).clone();
  out.narrow(1, 1, d - 1).add_(taps.select(2, 0).narrow(1, 0, d - 1));
  out.narrow(1, 0, d - 1).add_(taps.select(2, 2).narrow(1, 1, d - 1));
  return out;
}

namespace {

// For output phase a (0 even, 1 odd) tap j of the 2-tap sub-kernel reads kernel index 3 - a - 2j:
// out[2m] = in[m-1] w[3] + in[m] w[1], out[2m+1] = in[m] w[2] + in[m+1] w[0].
torch::Tensor phase_taps(int64_t a) { return torch::tensor({3 - a, 1 - a}, torch::kLong); }

// [I,O,4,4,4] transposed-conv weight -> [O,I,2,2,2] direct-conv weight of phase (a, b, c).
torch::Tensor phase_weight(const torch::Tensor& weight, int64_t a, int64_t b, int64_t c) {
  const torch::Tensor device_taps[3] = {phase_taps(a).to(weight.device()),
                                        phase_taps(b).to(weight.device()),
                                        phase_taps(c).to(weight.device())};
  return weight.index_select(2, device_taps[0])
      .index_select(3, device_taps[1])
      .index_select(4, device_taps[2])
      .transpose(0, 1)
      .contiguous();
}

}  // namespace

torch::Tensor conv_transpose3d_k4s2p1(const torch::Tensor& input, const torch::Tensor& weight,
                                      const torch::Tensor& bias) {
  TORCH_CHECK(
      weight.dim() == 5 && weight.size(2) == 4 && weight.size(3) == 4 && weight.size(4) == 4,
      "conv_transpose3d_k4s2p1 needs a 4x4x4 kernel, got ", weight.sizes());
  if (input.is_cpu() && at::autocast::is_cpu_enabled() &&
      input.scalar_type() == at::autocast::get_autocast_cpu_dtype()) {
    // CPU autocast runs conv_transpose3d in float32 (LibTorch 1.13's policy), there on its slow
    // path (~60 GFLOP/s): the same float32 result through the phases on oneDNN.
    return conv_transpose3d_k4s2p1(input.to(torch::kFloat32), weight, bias);
  }
  if (!uses_onednn(input)) return torch::conv_transpose3d(input, weight, bias, 2, 1);
  const int64_t b = input.size(0), d = input.size(2), h = input.size(3), w = input.size(4);
  const int64_t out = weight.size(1);
  // The eight phases as the output channels of one 2x2x2 convolution with padding 1: output
  // position m along an axis reads input positions m - 1 and m, so phase a takes positions
  // a .. a + n - 1. One convolution with 8 O outputs ran the 1/4 hourglass's layer at ~3x the
  // rate of eight with O, and reads the input in place of eight padded windows.
  const auto all_phases = [&] {
    std::vector<torch::Tensor> weights;
    for (int64_t a = 0; a < 2; ++a) {
      for (int64_t p = 0; p < 2; ++p) {
        for (int64_t q = 0; q < 2; ++q) weights.push_back(phase_weight(weight, a, p, q));
      }
    }
    return ConvWeights{torch::cat(weights, 0), bias.defined() ? bias.repeat({8}) : bias};
  };
  const ConvWeights phased = torch::GradMode::is_enabled()
                                 ? all_phases()
                                 : derived_weights("3d phases", {weight, bias}, all_phases);
  const torch::Tensor y = conv3d(input, phased.weight, phased.bias, 1, 1);  // [B,8O,D+1,H+1,W+1]
  std::vector<torch::Tensor> phases;
  for (int64_t a = 0; a < 2; ++a) {
    for (int64_t p = 0; p < 2; ++p) {
      for (int64_t q = 0; q < 2; ++q) {
        phases.push_back(y.narrow(1, (a * 4 + p * 2 + q) * out, out)
                             .narrow(2, a, d)
                             .narrow(3, p, h)
                             .narrow(4, q, w));
      }
    }
  }
  if (!torch::GradMode::is_enabled()) {
    // Each phase written into its strided view of the output: one pass, not a stack and a copy.
    torch::Tensor result = torch::empty({b, out, 2 * d, 2 * h, 2 * w}, y.options());
    const torch::Tensor grid = result.view({b, out, d, 2, h, 2, w, 2});
    for (int64_t phase = 0; phase < 8; ++phase) {
      grid.select(7, phase % 2).select(5, phase / 2 % 2).select(3, phase / 4).copy_(phases[phase]);
    }
    return result;
  }
  // [2*2*2*B, O, D, H, W] -> [2,2,2,B,O,D,H,W] -> [B,O,D,2,H,2,W,2] -> [B,O,2D,2H,2W]
  return torch::stack(phases, 0)
      .view({2, 2, 2, b, out, d, h, w})
      .permute({3, 4, 5, 0, 6, 1, 7, 2})
      .reshape({b, out, 2 * d, 2 * h, 2 * w});
}

}  // namespace tistsl::model
