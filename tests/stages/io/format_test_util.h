// Helpers shared by the file-format tests: raw file bytes and checks on error messages.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace tistsl::testing {

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The sorted names in `dir`, to check that a write left no temporary file behind.
inline std::vector<std::string> file_names(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The message of the std::runtime_error that `call` throws, or "" when it throws none.
template <typename Call>
std::string runtime_error_of(Call&& call) {
  try {
    call();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Expects `call` to throw std::runtime_error with one line naming `path` and containing `rule`.
template <typename Call>
void expect_rejected(Call&& call, const std::string& path, const std::string& rule) {
  const std::string message = runtime_error_of(call);
  EXPECT_NE(message.find(path), std::string::npos) << "message: '" << message << "'";
  EXPECT_NE(message.find(rule), std::string::npos) << "message: '" << message << "'";
  EXPECT_EQ(message.find('\n'), std::string::npos) << "message: '" << message << "'";
}

}  // namespace tistsl::testing
