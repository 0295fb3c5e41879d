#include "stages/io/png16.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core/check.hpp>
#include <stdexcept>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

const char* const kFormat = "disparity image";

void check_scale(const std::string& function, const std::string& path, double scale) {
  if (!std::isfinite(scale) || scale <= 0.0) {
    throw std::invalid_argument(function + " '" + path +
                                "': scale must be finite and positive, got " +
                                std::to_string(scale));
  }
}

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error(std::string(kFormat) + " '" + path + "': " + rule);
}

cv::Mat decode_single_channel(const std::string& path) {
  const cv::Mat raw = decode_image(read_binary_file(path, kFormat), path, kFormat);
  if (raw.channels() != 1) {
    fail(path, "must have one channel, got " + std::to_string(raw.channels()));
  }
  if (raw.depth() != CV_8U && raw.depth() != CV_16U) {
    fail(path,
         std::string("must hold 8- or 16-bit samples, got ") + cv::depthToString(raw.depth()));
  }
  return raw;
}

}  // namespace

cv::Mat read_scaled_disparity(const std::string& path, double scale) {
  check_scale("read_scaled_disparity", path, scale);
  const cv::Mat raw = decode_single_channel(path);
  cv::Mat disparity;
  raw.convertTo(disparity, CV_32F, 1.0 / scale);
  return disparity;
}

cv::Mat read_png16_disparity(const std::string& path, double scale) {
  check_scale("read_png16_disparity", path, scale);
  const cv::Mat raw = decode_single_channel(path);
  if (raw.depth() != CV_16U) fail(path, "must hold 16-bit samples (KITTI PNG16), got 8-bit");
  cv::Mat disparity;
  raw.convertTo(disparity, CV_32F, 1.0 / scale);
  return disparity;
}

void write_png16_disparity(const std::string& path, const cv::Mat& disparity, double scale) {
  if (disparity.empty() || disparity.type() != CV_32FC1) {
    throw std::invalid_argument("write_png16_disparity '" + path +
                                "': disparity must be a non-empty CV_32FC1 matrix");
  }
  check_scale("write_png16_disparity", path, scale);
  cv::Mat stored(disparity.size(), CV_16UC1);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* in = disparity.ptr<float>(y);
    uint16_t* out = stored.ptr<uint16_t>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const double value = static_cast<double>(in[x]) * scale;
      out[x] = std::isfinite(in[x]) && in[x] > 0.0f
                   ? static_cast<uint16_t>(std::min(std::round(value), 65535.0))
                   : 0;
    }
  }
  encode_image_file_atomic(path, kFormat, ".png", stored);
}

}  // namespace tistsl::stages
