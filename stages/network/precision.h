// Numeric precision of network inference, chosen by the stage that owns the model.
#pragma once

#include <torch/torch.h>

#include <string>

#include "stages/network/precision_choice.h"

namespace tistsl::stages {

// The choice made: auto is bf16 where `device` computes bf16 natively (native_bf16), fp32
// elsewhere.
Precision resolve_precision(const PrecisionChoice& choice, const torch::Device& device);

// parse_precision_choice, then resolve_precision: for a stage option's text.
Precision parse_precision(const std::string& name, const torch::Device& device = torch::kCPU);

// Whether bf16 runs at least as fast as fp32 here: a GPU, or a CPU with AVX-512 BF16 or AMX
// (read from /proc/cpuinfo; false where that is absent). Elsewhere oneDNN emulates bf16 with
// conversions and autocast only adds them.
bool native_bf16(const torch::Device& device);

// While alive on this thread, runs LibTorch operators at `precision` on `device`: bf16 through
// autocast (convolutions and matrix products in bf16, reductions and the rest in fp32).
// Restores the previous autocast state on destruction.
class PrecisionScope {
 public:
  PrecisionScope(Precision precision, const torch::Device& device);
  ~PrecisionScope();
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  bool cpu_was_enabled_;
  bool gpu_was_enabled_;
  at::ScalarType cpu_dtype_;
  at::ScalarType gpu_dtype_;
};

// Waits for queued device work (no-op on the CPU), so timings cover the whole computation.
void synchronize(const torch::Device& device);

}  // namespace tistsl::stages
