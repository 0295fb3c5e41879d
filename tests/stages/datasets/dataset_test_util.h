// Helpers for the dataset adapter tests: synthetic textured stereo pairs and the check that a
// frame's ground truth explains its right image.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "stages/video/stereo_sequence.h"

namespace tistsl::stages::testing {

// A smooth random BGR texture (blurred uniform noise, contrast stretched), deterministic per seed.
inline cv::Mat random_texture(cv::Size size, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat noise(size, CV_32FC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::Mat image;
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  noise.convertTo(image, CV_8UC3);
  return image;
}

// The right view of `left` for a constant disparity d: right(x) = left(x + d).
inline cv::Mat shift_left(const cv::Mat& left, int d) {
  cv::Mat right(left.size(), left.type(), cv::Scalar::all(0));
  left(cv::Rect(d, 0, left.cols - d, left.rows))
      .copyTo(right(cv::Rect(0, 0, left.cols - d, left.rows)));
  return right;
}

inline void write_image(const std::string& path, const cv::Mat& image) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  ASSERT_TRUE(cv::imwrite(path, image)) << path;
}

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  FILE* file = std::fopen(path.c_str(), "wb");
  ASSERT_NE(file, nullptr) << path;
  std::fwrite(text.data(), 1, text.size(), file);
  std::fclose(file);
}

struct WarpErrors {
  double warped = 0.0;  // mean |left(x) - right(x - d)| (grey, right sampled bilinearly)
  double zero = 0.0;    // mean |left(x) - right(x)| on the same pixels
  int64_t pixels = 0;   // pixels with known disparity whose match lies inside the right image
  double ratio() const { return warped > 0.0 ? zero / warped : 1e9; }
};

inline WarpErrors warp_errors(const StereoFrame& frame, float scale = 1.0f) {
  cv::Mat left, right;
  cv::cvtColor(frame.left, left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame.right, right, cv::COLOR_BGR2GRAY);
  left.convertTo(left, CV_32F);
  right.convertTo(right, CV_32F);
  WarpErrors errors;
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x < left.cols; ++x) {
      const float d = frame.disparity.at<float>(y, x) * scale;
      const double xr = x - static_cast<double>(d);
      if (!(d > 0.0f) || xr < 0.0 || xr > right.cols - 1) continue;
      const int x0 = std::min(static_cast<int>(xr), right.cols - 2);
      const double t = xr - x0;
      const double sample = (1.0 - t) * right.at<float>(y, x0) + t * right.at<float>(y, x0 + 1);
      errors.warped += std::abs(left.at<float>(y, x) - sample);
      errors.zero += std::abs(left.at<float>(y, x) - right.at<float>(y, x));
      ++errors.pixels;
    }
  }
  errors.warped /= std::max<int64_t>(errors.pixels, 1);
  errors.zero /= std::max<int64_t>(errors.pixels, 1);
  return errors;
}

}  // namespace tistsl::stages::testing
