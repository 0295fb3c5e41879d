#include "stages/datasets/layout.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "stages/video/image_sequence.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

std::vector<fs::path> list_files(const fs::path& dir, const std::vector<std::string>& extensions) {
  std::vector<fs::path> files;
  std::error_code error;
  if (!fs::is_directory(dir, error)) return files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    if (!entry.is_regular_file(error)) continue;
    const std::string extension = lower(entry.path().extension().string());
    if (std::find(extensions.begin(), extensions.end(), extension) != extensions.end()) {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  return files;
}

std::vector<fs::path> list_dirs(const fs::path& dir) {
  std::vector<fs::path> dirs;
  std::error_code error;
  if (!fs::is_directory(dir, error)) return dirs;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    if (entry.is_directory(error)) dirs.push_back(entry.path());
  }
  std::sort(dirs.begin(), dirs.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  return dirs;
}

fs::path normal_path(const std::string& root) {
  fs::path absolute = fs::absolute(fs::path(root)).lexically_normal();
  return absolute.filename().empty() ? absolute.parent_path() : absolute;
}

bool is_dir(const fs::path& path) {
  std::error_code error;
  return fs::is_directory(path, error);
}

bool is_file(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

std::optional<int> numbered_name(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) {
    return std::nullopt;
  }
  const std::string digits = name.substr(prefix.size());
  if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), is_digit)) {
    return std::nullopt;
  }
  return std::stoi(digits);
}

std::optional<fs::path> first_existing(const fs::path& dir,
                                       const std::vector<std::string>& candidates) {
  for (const std::string& name : candidates) {
    if (is_file(dir / name)) return dir / name;
  }
  return std::nullopt;
}

std::vector<double> parse_numbers(std::string text) {
  for (char& c : text) {
    if (c == '[' || c == ']' || c == ';' || c == ',') c = ' ';
  }
  std::istringstream in(text);
  std::vector<double> numbers;
  double value = 0.0;
  while (in >> value) numbers.push_back(value);
  if (!in.eof()) numbers.clear();
  return numbers;
}

std::string relative_name(const fs::path& root, const fs::path& path) {
  const fs::path full = normal_path(path.string());
  const fs::path relative = full.lexically_relative(normal_path(root.string()));
  if (relative.empty() || relative == ".") return full.filename().generic_string();
  return relative.generic_string();
}

void fail_dataset(const std::string& kind, const std::string& root, const std::string& rule) {
  throw std::runtime_error(kind + " dataset '" + root + "': " + rule);
}

StereoGeometry rectified_geometry(double focal_px, double cx, double cy, double baseline_mm,
                                  double doffs) {
  if (!std::isfinite(focal_px) || focal_px <= 0.0 || !std::isfinite(baseline_mm) ||
      baseline_mm <= 0.0) {
    throw std::invalid_argument(
        "rectified_geometry: focal length and baseline must be finite and positive, got " +
        std::to_string(focal_px) + " and " + std::to_string(baseline_mm));
  }
  cv::Mat Q = cv::Mat::zeros(4, 4, CV_64F);
  Q.at<double>(0, 0) = 1.0;
  Q.at<double>(0, 3) = -cx;
  Q.at<double>(1, 1) = 1.0;
  Q.at<double>(1, 3) = -cy;
  Q.at<double>(2, 3) = focal_px;
  Q.at<double>(3, 2) = 1.0 / baseline_mm;
  Q.at<double>(3, 3) = doffs / baseline_mm;
  return geometry_from_q(Q);
}

}  // namespace tistsl::stages
