// The stage registry: names used on the command line -> factories of stages.
//
// Built-in stages are added by one explicit call from main (register_builtin_stages, no static
// initialisers); plugins add theirs from a shared library that exports
//   extern "C" void tistsl_register_stages(tistsl::StageRegistry& registry);
// (see plugins/temporal_median/). The add_* functions are defined in this header so that a plugin
// needs only the headers and OpenCV, not the project's libraries.
// Threading: fill the registry before any run; create_* and list() may then be called from any
// thread (they only read).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/stage.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::pipeline {

// A source opens INPUT (a path or a dataset locator) with the run's options.
using SourceFactory = std::function<stages::SequencePtr(const std::string& input,
                                                        const stages::StageOptions& options)>;
template <typename T>
using StageFactory = std::function<std::unique_ptr<T>(const stages::StageOptions& options)>;

struct StageInfo {
  std::string name;  // the name used on the command line
  stages::StageKind kind;
  std::string description;  // one line
  std::string origin;       // "built-in" or the path of the plugin that added it
};

// The symbol every plugin exports, and its type.
constexpr const char* kPluginEntryPoint = "tistsl_register_stages";

// Declares a plugin's entry point visible even when the plugin hides its other symbols:
//   TISTSL_PLUGIN_EXPORT void tistsl_register_stages(tistsl::StageRegistry& registry) { ... }
#define TISTSL_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))

class StageRegistry {
 public:
  // Each throws std::invalid_argument when the name is empty or already taken within its kind.
  void add_source(const std::string& name, const std::string& description, SourceFactory f) {
    add(sources_, stages::StageKind::kSource, name, description, std::move(f));
  }
  void add_transform(const std::string& name, const std::string& description,
                     StageFactory<stages::FrameTransformStage> f) {
    add(transforms_, stages::StageKind::kFrameTransform, name, description, std::move(f));
  }
  void add_matcher(const std::string& name, const std::string& description,
                   StageFactory<stages::MatcherStage> f) {
    add(matchers_, stages::StageKind::kMatcher, name, description, std::move(f));
  }
  void add_post_process(const std::string& name, const std::string& description,
                        StageFactory<stages::PostProcessStage> f) {
    add(post_, stages::StageKind::kPostProcess, name, description, std::move(f));
  }
  void add_sink(const std::string& name, const std::string& description,
                StageFactory<stages::SinkStage> f) {
    add(sinks_, stages::StageKind::kSink, name, description, std::move(f));
  }

  // Each throws std::invalid_argument("unknown KIND 'NAME': registered KINDs are a, b (see
  // `tistsl stages`)") for a name not registered; the factory's own exceptions pass through.
  stages::SequencePtr create_source(const std::string& name, const std::string& input,
                                    const stages::StageOptions& options) const;
  std::unique_ptr<stages::FrameTransformStage> create_transform(
      const std::string& name, const stages::StageOptions& options) const;
  std::unique_ptr<stages::MatcherStage> create_matcher(const std::string& name,
                                                       const stages::StageOptions& options) const;
  std::unique_ptr<stages::PostProcessStage> create_post_process(
      const std::string& name, const stages::StageOptions& options) const;
  std::unique_ptr<stages::SinkStage> create_sink(const std::string& name,
                                                 const stages::StageOptions& options) const;

  bool contains(stages::StageKind kind, const std::string& name) const;
  // Every stage, by kind (source first) then name.
  std::vector<StageInfo> list() const;
  // The origin recorded for stages added from now on ("built-in" until a plugin loads).
  void set_origin(const std::string& origin) { origin_ = origin; }
  const std::string& origin() const { return origin_; }

 private:
  template <typename F>
  struct Entry {
    StageInfo info;
    F factory;
  };
  template <typename F>
  using Table = std::map<std::string, Entry<F>>;

  template <typename F>
  void add(Table<F>& table, stages::StageKind kind, const std::string& name,
           const std::string& description, F factory) {
    const std::string what = std::string(stages::kind_name(kind)) + " '" + name + "'";
    if (name.empty()) throw std::invalid_argument("a stage name must not be empty");
    if (!factory) throw std::invalid_argument(what + ": the factory is empty");
    const auto it = table.find(name);
    if (it != table.end()) {
      throw std::invalid_argument(what + " is already registered (by " + it->second.info.origin +
                                  ")");
    }
    table.emplace(name, Entry<F>{{name, kind, description, origin_}, std::move(factory)});
  }

  Table<SourceFactory> sources_;
  Table<StageFactory<stages::FrameTransformStage>> transforms_;
  Table<StageFactory<stages::MatcherStage>> matchers_;
  Table<StageFactory<stages::PostProcessStage>> post_;
  Table<StageFactory<stages::SinkStage>> sinks_;
  std::string origin_ = "built-in";
};

using PluginEntryPoint = void (*)(StageRegistry&);

}  // namespace tistsl::pipeline

namespace tistsl {
using StageRegistry = pipeline::StageRegistry;  // the name plugins use
}  // namespace tistsl
