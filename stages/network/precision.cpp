#include "stages/network/precision.h"

#include <ATen/autocast_mode.h>
#include <torch/cuda.h>

#include <fstream>
#include <stdexcept>

namespace tistsl::stages {

namespace {

// The CPU's feature flags, each surrounded by spaces, or "" where /proc/cpuinfo is absent.
std::string cpu_flags() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("flags", 0) == 0) return line.substr(line.find(':') + 1) + " ";
  }
  return "";
}

}  // namespace

bool native_bf16(const torch::Device& device) {
  if (device.is_cuda()) return true;
  static const bool cpu = [] {
    const std::string flags = cpu_flags();
    return flags.find(" avx512_bf16 ") != std::string::npos ||
           flags.find(" amx_bf16 ") != std::string::npos;
  }();
  return cpu;
}

Precision resolve_precision(const PrecisionChoice& choice, const torch::Device& device) {
  if (choice) return *choice;
  return native_bf16(device) ? Precision::kBFloat16 : Precision::kFloat32;
}

Precision parse_precision(const std::string& name, const torch::Device& device) {
  return resolve_precision(parse_precision_choice(name), device);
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
