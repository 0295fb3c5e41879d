// Numeric precision of network inference, chosen by the stage that owns the model.
#pragma once

#include <torch/torch.h>

#include <string>

namespace tistsl::stages {

enum class Precision { kFloat32, kBFloat16 };

// "fp32" | "bf16" | "auto"; auto is bf16 where `device` computes bf16 natively (native_bf16) and
// fp32 elsewhere. Throws std::invalid_argument naming the accepted values.
Precision parse_precision(const std::string& name, const torch::Device& device = torch::kCPU);

// "fp32" | "bf16", the names parse_precision reads.
std::string precision_name(Precision precision);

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
