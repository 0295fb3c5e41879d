#include "stages/precision.h"

#include <ATen/autocast_mode.h>
#include <torch/cuda.h>

#include <stdexcept>

namespace tistsl::stages {

Precision parse_precision(const std::string& name) {
  if (name == "fp32") return Precision::kFloat32;
  if (name == "bf16") return Precision::kBFloat16;
  throw std::invalid_argument("--precision must be fp32 or bf16, got '" + name + "'");
}

PrecisionScope::PrecisionScope(Precision precision, const torch::Device& device)
    : cpu_was_enabled_(at::autocast::is_cpu_enabled()),
      gpu_was_enabled_(at::autocast::is_enabled()),
      cpu_dtype_(at::autocast::get_autocast_cpu_dtype()),
      gpu_dtype_(at::autocast::get_autocast_gpu_dtype()) {
  if (precision != Precision::kBFloat16) return;
  if (device.is_cuda()) {
    at::autocast::set_autocast_gpu_dtype(at::kBFloat16);
    at::autocast::set_enabled(true);
  } else {
    at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
    at::autocast::set_cpu_enabled(true);
  }
}

PrecisionScope::~PrecisionScope() {
  at::autocast::set_cpu_enabled(cpu_was_enabled_);
  at::autocast::set_enabled(gpu_was_enabled_);
  at::autocast::set_autocast_cpu_dtype(cpu_dtype_);
  at::autocast::set_autocast_gpu_dtype(gpu_dtype_);
  at::autocast::clear_cache();
}

void synchronize(const torch::Device& device) {
  if (device.is_cuda()) torch::cuda::synchronize(device.index());
}

}  // namespace tistsl::stages
