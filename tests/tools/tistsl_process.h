// Runs the real tistsl binary from tool tests.
#pragma once

#include <array>
#include <cstdio>
#include <string>

namespace tistsl::testing {

struct CommandResult {
  int status;          // as returned by pclose: 0 on success
  std::string output;  // stdout, and stderr unless dropped
};

inline CommandResult run_tistsl(const std::string& arguments, bool merge_stderr = true) {
  const std::string command =
      std::string(TISTSL_EXECUTABLE) + " " + arguments + (merge_stderr ? " 2>&1" : " 2>/dev/null");
  CommandResult result{0, ""};
  FILE* pipe = popen(command.c_str(), "r");
  std::array<char, 512> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) result.output += buffer.data();
  result.status = pclose(pipe);
  return result;
}

}  // namespace tistsl::testing
