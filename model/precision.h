// The official code's `.float()` casts: under bf16/fp16 autocast they lift the numerically
// sensitive steps (geometry volume, GRU state, upsampling) to float32. A model run in float64
// (the data-parallel equivalence tests) stays in float64.
#pragma once

#include <ATen/autocast_mode.h>
#include <torch/torch.h>

namespace tistsl::model {

inline torch::ScalarType at_least_float32(torch::ScalarType type) {
  return type == torch::kDouble ? torch::kDouble : torch::kFloat32;
}

inline torch::Tensor at_least_float32(const torch::Tensor& x) {
  return x.to(at_least_float32(x.scalar_type()));
}

// The type a convolution computes in for input x: the autocast type where autocast is on for x's
// device (float64 stays), else x's own. Casting a convolution's inputs to it before concatenating
// them gives exactly the numbers autocast would, moving half the bytes.
inline torch::ScalarType convolution_type(const torch::Tensor& x) {
  if (x.scalar_type() == torch::kDouble) return torch::kDouble;
  if (x.is_cpu() && at::autocast::is_cpu_enabled()) return at::autocast::get_autocast_cpu_dtype();
  if (x.is_cuda() && at::autocast::is_enabled()) return at::autocast::get_autocast_gpu_dtype();
  return x.scalar_type();
}

}  // namespace tistsl::model
