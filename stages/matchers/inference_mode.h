// The inference modes of a matcher over a sequence, their names and their one rule. Header-only
// and dependency-free, like stages/stage.h, so that plugins can read the "mode" option with it.
#pragma once

#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace tistsl::stages {

// How a sequence is matched (tistsl infer --mode): each frame on its own (ip), forward through
// time with the matcher's state (fvp, paper Sec. III-A), or forward and backward with ST-CFM
// (bidirectional). Commands hold the typed value; a matcher reads it from its "mode" option,
// which carries inference_mode_name(), because plugins are made from StageOptions' text.
enum class InferenceMode { kImage, kForward, kBidirectional };

inline constexpr InferenceMode kInferenceModes[] = {InferenceMode::kImage, InferenceMode::kForward,
                                                    InferenceMode::kBidirectional};

inline std::vector<InferenceMode> all_inference_modes() {
  return {std::begin(kInferenceModes), std::end(kInferenceModes)};
}

// "ip", "fvp", "bidirectional": the names parse_inference_mode reads.
inline const char* inference_mode_name(InferenceMode mode) {
  switch (mode) {
    case InferenceMode::kImage:
      return "ip";
    case InferenceMode::kForward:
      return "fvp";
    case InferenceMode::kBidirectional:
      return "bidirectional";
  }
  return "unknown";
}

// The rule for a choice among `allowed`: "must be ip, fvp or bidirectional".
inline std::string inference_mode_rule(
    const std::vector<InferenceMode>& allowed = all_inference_modes()) {
  std::string rule = "must be ";
  for (std::size_t i = 0; i < allowed.size(); ++i) {
    if (i > 0) rule += i + 1 == allowed.size() ? " or " : ", ";
    rule += inference_mode_name(allowed[i]);
  }
  return rule;
}

// The mode named `name` if it is one of `allowed` (default: all); nullopt otherwise.
inline std::optional<InferenceMode> find_inference_mode(
    const std::string& name, const std::vector<InferenceMode>& allowed = all_inference_modes()) {
  for (InferenceMode mode : allowed) {
    if (name == inference_mode_name(mode)) return mode;
  }
  return std::nullopt;
}

// The mode named `name`, read where text enters (a flag, a stage option, a config key `what`).
// Throws std::invalid_argument "<what> must be ip or fvp<reason>, got 'x'".
inline InferenceMode parse_inference_mode(
    const std::string& name, const std::string& what,
    const std::vector<InferenceMode>& allowed = all_inference_modes(),
    const std::string& reason = "") {
  if (const std::optional<InferenceMode> mode = find_inference_mode(name, allowed)) return *mode;
  throw std::invalid_argument(what + " " + inference_mode_rule(allowed) + reason + ", got '" +
                              name + "'");
}

}  // namespace tistsl::stages
