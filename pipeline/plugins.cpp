#include "pipeline/plugins.h"

#include <dlfcn.h>

#include <stdexcept>

namespace tistsl::pipeline {

namespace {

// Restores the registry's origin however the entry point returns.
class OriginScope {
 public:
  OriginScope(StageRegistry& registry, const std::string& origin)
      : registry_(registry), previous_(registry.origin()) {
    registry_.set_origin(origin);
  }
  ~OriginScope() { registry_.set_origin(previous_); }

 private:
  StageRegistry& registry_;
  std::string previous_;
};

}  // namespace

void load_plugin(StageRegistry& registry, const std::string& path) {
  // A bare name would make dlopen search the library path; plugins are always given as files.
  const std::string file = path.find('/') == std::string::npos ? "./" + path : path;
  // RTLD_NOW reports missing symbols here rather than in the middle of a run.
  void* library = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr) {
    const char* reason = dlerror();
    throw std::runtime_error("plugin '" + path +
                             "': cannot load: " + (reason ? reason : "unknown dlopen error"));
  }
  dlerror();
  void* symbol = dlsym(library, kPluginEntryPoint);
  if (symbol == nullptr) {
    dlclose(library);
    throw std::runtime_error("plugin '" + path + "': exports no extern \"C\" " + kPluginEntryPoint +
                             "(tistsl::StageRegistry&)");
  }
  const OriginScope origin(registry, path);
  reinterpret_cast<PluginEntryPoint>(symbol)(registry);
}

}  // namespace tistsl::pipeline
