#include "stages/video/ground_truth.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "stages/io/flo.h"
#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// Unknown values of every source format end as 0, the project's one marker for "no ground truth".
void zero_unknown(cv::Mat& map, float max_magnitude) {
  auto* data = map.ptr<float>();
  const std::size_t count = map.total() * static_cast<std::size_t>(map.channels());
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(data[i]) || std::abs(data[i]) > max_magnitude) data[i] = 0.0f;
  }
}

}  // namespace

std::map<std::string, std::string> index_ground_truth(
    const std::string& folder, std::initializer_list<const char*> extensions) {
  std::map<std::string, std::string> index;
  std::map<std::string, std::size_t> rank;
  std::error_code error;
  if (!fs::is_directory(folder, error)) return index;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.' || !entry.is_regular_file(error)) continue;
    const std::string ext = lower(entry.path().extension().string());
    const auto found = std::find_if(extensions.begin(), extensions.end(),
                                    [&](const char* known) { return ext == known; });
    if (found == extensions.end()) continue;
    const std::size_t preference = static_cast<std::size_t>(found - extensions.begin());
    const std::string stem = entry.path().stem().string();
    const auto known = rank.find(stem);
    if (known != rank.end() && known->second <= preference) continue;
    rank[stem] = preference;
    index[stem] = entry.path().string();
  }
  return index;
}

cv::Mat read_disparity_ground_truth(const std::string& path) {
  const std::string ext = lower(fs::path(path).extension().string());
  cv::Mat disparity;
  if (ext == ".pfm") {
    disparity = read_pfm(path);
  } else if (ext == ".png") {
    disparity = read_png16_disparity(path);
  } else if (ext == ".tif" || ext == ".tiff") {
    disparity = read_float_tiff(path);
  } else {
    throw std::runtime_error("disparity '" + path +
                             "': unknown ground-truth format (expected .pfm, .png, .tif, .tiff)");
  }
  if (disparity.channels() != 1) {
    throw std::runtime_error("disparity '" + path + "': has " +
                             std::to_string(disparity.channels()) + " channels; expected 1");
  }
  disparity = disparity.clone();
  zero_unknown(disparity, std::numeric_limits<float>::max());
  cv::max(disparity, 0.0, disparity);
  return disparity;
}

cv::Mat read_flow_ground_truth(const std::string& path) {
  cv::Mat flow = read_flo(path).clone();
  zero_unknown(flow, 1e9f);
  return flow;
}

}  // namespace tistsl::stages
