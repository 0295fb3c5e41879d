#include "stages/io/disparity_color.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

bool is_valid(float d) { return std::isfinite(d) && d > 0.0f; }

void require_disparity(const cv::Mat& disparity, const char* function) {
  if (disparity.empty() || disparity.type() != CV_32FC1) {
    throw std::invalid_argument(std::string(function) +
                                ": disparity must be a non-empty CV_32FC1 matrix");
  }
}

// Nearest-rank percentile of `values` (non-empty); reorders `values`.
float percentile(std::vector<float>& values, double fraction) {
  const auto rank = static_cast<size_t>(std::ceil(fraction * values.size()));
  const size_t index = std::min(values.size() - 1, rank == 0 ? 0 : rank - 1);
  std::nth_element(values.begin(), values.begin() + index, values.end());
  return values[index];
}

}  // namespace

cv::Mat colorize_disparity(const cv::Mat& disparity_f32, float min_disp, float max_disp,
                           int colormap) {
  require_disparity(disparity_f32, "colorize_disparity");
  if (!std::isfinite(min_disp) || !std::isfinite(max_disp) || !(max_disp > min_disp)) {
    throw std::invalid_argument(
        "colorize_disparity: max_disp must be > min_disp (both finite), got [" +
        std::to_string(min_disp) + ", " + std::to_string(max_disp) + "]");
  }
  cv::Mat index(disparity_f32.size(), CV_8UC1);
  cv::Mat valid(disparity_f32.size(), CV_8UC1);
  const float scale = 255.0f / (max_disp - min_disp);
  for (int y = 0; y < disparity_f32.rows; ++y) {
    const float* d = disparity_f32.ptr<float>(y);
    for (int x = 0; x < disparity_f32.cols; ++x) {
      const float t = std::clamp((d[x] - min_disp) * scale, 0.0f, 255.0f);
      valid.at<uint8_t>(y, x) = is_valid(d[x]) ? 255 : 0;
      index.at<uint8_t>(y, x) = is_valid(d[x]) ? static_cast<uint8_t>(std::lround(t)) : 0;
    }
  }
  cv::Mat color;
  cv::applyColorMap(index, color, colormap);
  color.setTo(cv::Scalar::all(0), valid == 0);
  return color;
}

std::pair<float, float> disparity_range(const cv::Mat& disparity_f32) {
  require_disparity(disparity_f32, "disparity_range");
  std::vector<float> values;
  values.reserve(disparity_f32.total());
  for (int y = 0; y < disparity_f32.rows; ++y) {
    const float* d = disparity_f32.ptr<float>(y);
    for (int x = 0; x < disparity_f32.cols; ++x) {
      if (is_valid(d[x])) values.push_back(d[x]);
    }
  }
  if (values.empty()) return {0.0f, 1.0f};
  const float low = percentile(values, 0.01);
  const float high = percentile(values, 0.99);
  if (high > low) return {low, high};
  return {low - 0.5f, low + 0.5f};
}

void write_png_atomic(const std::string& path, const cv::Mat& image) {
  encode_image_file_atomic(path, "PNG", ".png", image);
}

}  // namespace tistsl::stages
