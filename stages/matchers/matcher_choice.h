// Which matcher a command runs, typed where its text enters (--matcher, a protocol method's
// "matcher" key). Header-only and dependency-free, like inference_mode.h.
#pragma once

#include <stdexcept>
#include <string>

namespace tistsl::stages {

// The registry names of the two built-in matchers (pipeline/builtin_stages.cpp registers them).
inline constexpr const char* kNetworkMatcherName = "tis";
inline constexpr const char* kSgbmMatcherName = "sgbm";

// auto: the network with weights (given or embedded), else SGBM (tools/cli/matcher_flags.h
// resolves it before anything runs). A plugin's matcher is any other registered name: the
// registry, which knows the plugins loaded by then, is the one place that checks it.
enum class MatcherKind { kAuto, kNetwork, kSgbm, kPlugin };

struct MatcherChoice {
  MatcherKind kind = MatcherKind::kAuto;
  std::string plugin;  // kPlugin only: the name the plugin registered

  bool network() const { return kind == MatcherKind::kNetwork; }
  bool operator==(const MatcherChoice& o) const { return kind == o.kind && plugin == o.plugin; }
  bool operator!=(const MatcherChoice& o) const { return !(*this == o); }
};

inline MatcherChoice network_matcher() { return {MatcherKind::kNetwork, {}}; }
inline MatcherChoice sgbm_matcher() { return {MatcherKind::kSgbm, {}}; }

// "auto", "tis", "sgbm" or the plugin's name: what parse_matcher_choice reads back, and, for every
// kind but auto, the name the stage registry creates the matcher by.
inline std::string matcher_choice_name(const MatcherChoice& choice) {
  switch (choice.kind) {
    case MatcherKind::kAuto:
      return "auto";
    case MatcherKind::kNetwork:
      return kNetworkMatcherName;
    case MatcherKind::kSgbm:
      return kSgbmMatcherName;
    case MatcherKind::kPlugin:
      return choice.plugin;
  }
  return "unknown";
}

// The choice named `text`, read where it enters (a flag or config key `what`). Throws
// std::invalid_argument "<what> must be auto, tis, sgbm or a plugin matcher's name, got ''" for an
// empty name (the registry refuses to register one).
inline MatcherChoice parse_matcher_choice(const std::string& text, const std::string& what) {
  if (text == "auto") return {};
  if (text == kNetworkMatcherName) return network_matcher();
  if (text == kSgbmMatcherName) return sgbm_matcher();
  if (text.empty()) {
    throw std::invalid_argument(what + " must be auto, " + kNetworkMatcherName + ", " +
                                kSgbmMatcherName + " or a plugin matcher's name, got '" + text +
                                "'");
  }
  return {MatcherKind::kPlugin, text};
}

}  // namespace tistsl::stages
