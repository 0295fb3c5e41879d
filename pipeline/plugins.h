// Loading stage plugins: shared libraries that add stages to a StageRegistry.
#pragma once

#include <string>

#include "pipeline/stage_registry.h"

namespace tistsl::pipeline {

// dlopen()s `path` and calls its `extern "C" void tistsl_register_stages(tistsl::StageRegistry&)`
// with `registry`; the stages it adds carry `path` as their origin. The library stays loaded for
// the life of the process (its stages' code lives there). Throws std::runtime_error("plugin
// 'PATH': ...") when the file cannot be loaded or lacks the entry point; exceptions thrown by the
// entry point pass through. Not thread-safe (it changes the registry).
void load_plugin(StageRegistry& registry, const std::string& path);

}  // namespace tistsl::pipeline
