#include "tests/test_paths.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>

namespace tistsl::testing {

namespace fs = std::filesystem;

std::string source_dir() { return TISTSL_SOURCE_DIR; }

std::string binary_dir() { return TISTSL_BINARY_DIR; }

std::optional<std::string> shared_dir() {
  if (const char* env = std::getenv("TISTSL_SHARED_DIR")) {
    if (fs::is_directory(env)) return std::string(env);
  }
  const fs::path candidate = fs::path(source_dir()).parent_path() / "shared";
  if (fs::is_directory(candidate / "fixtures")) return candidate.string();
  return std::nullopt;
}

// ctest runs tests of one binary in parallel processes: the pid keeps their directories apart.
std::string scratch_dir(const std::string& name) {
  static std::atomic<int> counter{0};
  const fs::path dir =
      fs::path(binary_dir()) / "test_scratch" /
      (name + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace tistsl::testing
