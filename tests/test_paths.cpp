#include "tests/test_paths.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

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

namespace {

// The directories handed out in this process, by lifetime: a protocol or training test writes
// hundreds of megabytes, and a suite that kept them all filled a CI machine's disk.
struct ScratchRegistry {
  std::mutex mutex;
  std::vector<fs::path> this_test;
  std::vector<fs::path> this_program;
};

ScratchRegistry& registry() {
  static ScratchRegistry instance;
  return instance;
}

bool keep_scratch() {
  const char* keep = std::getenv("TISTSL_KEEP_SCRATCH");
  return keep != nullptr && std::string(keep) != "0";
}

void remove_all_quietly(std::vector<fs::path>& dirs) {
  for (const fs::path& dir : dirs) {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
  dirs.clear();
}

// ctest runs tests of one binary in parallel processes: the pid keeps their directories apart.
fs::path fresh_dir(const std::string& name) {
  static std::atomic<int> counter{0};
  const fs::path dir = fs::path(binary_dir()) / "test_scratch" /
                       (name + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A failed test keeps its files for a look; a passed one leaves nothing behind.
class ScratchCleanup : public ::testing::EmptyTestEventListener {
  void OnTestEnd(const ::testing::TestInfo& info) override {
    ScratchRegistry& scratch = registry();
    const std::lock_guard<std::mutex> lock(scratch.mutex);
    if (info.result()->Passed() && !keep_scratch()) {
      remove_all_quietly(scratch.this_test);
    } else {
      scratch.this_test.clear();
    }
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    ScratchRegistry& scratch = registry();
    const std::lock_guard<std::mutex> lock(scratch.mutex);
    if (unit.Passed() && !keep_scratch()) remove_all_quietly(scratch.this_program);
  }
};

// Hands out a fresh directory that lives until the current test ends, or the program if
// `whole_program` or outside a test (a static initialiser).
std::string register_scratch(const std::string& name, bool whole_program) {
  const fs::path dir = fresh_dir(name);
  ScratchRegistry& scratch = registry();
  const std::lock_guard<std::mutex> lock(scratch.mutex);
  const bool in_test = ::testing::UnitTest::GetInstance()->current_test_info() != nullptr;
  (whole_program || !in_test ? scratch.this_program : scratch.this_test).push_back(dir);
  return dir.string();
}

}  // namespace

std::string scratch_dir(const std::string& name) { return register_scratch(name, false); }

std::string program_scratch_dir(const std::string& name) { return register_scratch(name, true); }

void install_scratch_cleanup() {
  ::testing::UnitTest::GetInstance()->listeners().Append(new ScratchCleanup);
}

}  // namespace tistsl::testing
