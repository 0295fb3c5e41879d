#include "stages/video/image_sequence.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include "stages/io/image_file.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

// Compares the digit runs starting at a[i] and b[j] by value; advances i and j past them.
int compare_numbers(const std::string& a, std::size_t& i, const std::string& b, std::size_t& j) {
  const auto run_end = [](const std::string& s, std::size_t k) {
    while (k < s.size() && std::isdigit(static_cast<unsigned char>(s[k]))) ++k;
    return k;
  };
  const std::size_t a_end = run_end(a, i);
  const std::size_t b_end = run_end(b, j);
  std::size_t a_start = i, b_start = j;
  while (a_start + 1 < a_end && a[a_start] == '0') ++a_start;
  while (b_start + 1 < b_end && b[b_start] == '0') ++b_start;
  int order = 0;
  if (a_end - a_start != b_end - b_start) {
    order = a_end - a_start < b_end - b_start ? -1 : 1;
  } else {
    order = a.compare(a_start, a_end - a_start, b, b_start, b_end - b_start);
  }
  if (order == 0 && a_end - i != b_end - j) order = a_end - i < b_end - j ? -1 : 1;
  i = a_end;
  j = b_end;
  return order;
}

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool a_digit = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool b_digit = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (a_digit && b_digit) {
      const int order = compare_numbers(a, i, b, j);
      if (order != 0) return order < 0;
      continue;
    }
    if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}

std::vector<std::string> list_image_files(const std::string& folder) {
  std::error_code error;
  if (!fs::exists(folder, error)) {
    throw std::runtime_error("image folder '" + folder + "': does not exist");
  }
  if (!fs::is_directory(folder, error)) {
    throw std::runtime_error("image folder '" + folder + "': is not a folder");
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.' || !entry.is_regular_file(error)) continue;
    if (is_image_file(name)) names.push_back(name);
  }
  if (names.empty()) {
    throw std::runtime_error("image folder '" + folder +
                             "': holds no images (png, jpg, jpeg, tif, tiff, bmp, ppm)");
  }
  std::sort(names.begin(), names.end(), natural_less);
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& name : names) paths.push_back((fs::path(folder) / name).string());
  return paths;
}

}  // namespace tistsl::stages
