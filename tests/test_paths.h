// Where tests find the repository and the workplace's shared fixtures.
#pragma once

#include <optional>
#include <string>

namespace tistsl::testing {

// The repository root (compile-time constant).
std::string source_dir();

// The build directory, for scratch files.
std::string binary_dir();

// `../shared` next to the repository (or $TISTSL_SHARED_DIR), if it exists.
std::optional<std::string> shared_dir();

// A fresh, empty scratch directory under the build tree, unique per call. It is removed when
// the current test ends if the test passed (kept for a look if it failed, or with
// TISTSL_KEEP_SCRATCH=1).
std::string scratch_dir(const std::string& name);

// As scratch_dir, for data written once and reused by several tests of one program: removed
// when the program ends if every test passed.
std::string program_scratch_dir(const std::string& name);

// Registers the listener that removes scratch directories; each test main calls it once.
void install_scratch_cleanup();

}  // namespace tistsl::testing

// Skips the current test with a clear message when ../shared is absent.
#define TISTSL_REQUIRE_SHARED(var)                                                   \
  const auto var##_opt = ::tistsl::testing::shared_dir();                            \
  if (!var##_opt) GTEST_SKIP() << "../shared is absent: fixture-based test skipped"; \
  const std::string var = *var##_opt
