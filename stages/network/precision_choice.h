// The precisions of network inference and their names, without LibTorch, so that the command line
// holds them typed (stages/network/precision.h runs them on a device).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

enum class Precision { kFloat32, kBFloat16 };

// What a user asks for: a precision, or auto (nullopt), which the device decides
// (resolve_precision in precision.h: bf16 where the device computes it natively).
using PrecisionChoice = std::optional<Precision>;

// "fp32" | "bf16", the names parse_precision_choice reads.
inline std::string precision_name(Precision precision) {
  return precision == Precision::kBFloat16 ? "bf16" : "fp32";
}

// "fp32", "bf16" or "auto".
inline std::string precision_choice_name(const PrecisionChoice& choice) {
  return choice ? precision_name(*choice) : "auto";
}

// Reads "fp32" | "bf16" | "auto" (nullopt) where text enters: a flag, a stage option, a config key
// `what`. Throws std::invalid_argument "--precision must be fp32, bf16 or auto, got 'x'".
inline PrecisionChoice parse_precision_choice(const std::string& name,
                                              const std::string& what = "--precision") {
  if (name == "fp32") return Precision::kFloat32;
  if (name == "bf16") return Precision::kBFloat16;
  if (name == "auto") return std::nullopt;
  throw std::invalid_argument(what + " must be fp32, bf16 or auto, got '" + name + "'");
}

}  // namespace tistsl::stages
