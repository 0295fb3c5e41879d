// The official code's `.float()` casts: under bf16/fp16 autocast they lift the numerically
// sensitive steps (geometry volume, GRU state, upsampling) to float32. A model run in float64
// (the data-parallel equivalence tests) stays in float64.
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

inline torch::ScalarType at_least_float32(torch::ScalarType type) {
  return type == torch::kDouble ? torch::kDouble : torch::kFloat32;
}

inline torch::Tensor at_least_float32(const torch::Tensor& x) {
  return x.to(at_least_float32(x.scalar_type()));
}

}  // namespace tistsl::model
