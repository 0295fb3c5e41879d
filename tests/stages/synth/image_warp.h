// Image warps for checking the synthetic ground truth: an image sampled where the disparity or
// flow says a pixel's match is, and the mean colour difference over a mask.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace tistsl::stages::testing {

// `image` sampled at (x + dx(x, y), y + dy(x, y)), bilinear, 0 outside; dy may be empty.
inline cv::Mat sample_shifted(const cv::Mat& image, const cv::Mat& dx, const cv::Mat& dy) {
  cv::Mat map_x(image.size(), CV_32FC1), map_y(image.size(), CV_32FC1);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      map_x.at<float>(y, x) = x + dx.at<float>(y, x);
      map_y.at<float>(y, x) = y + (dy.empty() ? 0.0f : dy.at<float>(y, x));
    }
  }
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

// Mean absolute difference over the pixels where `mask` is non-zero (all when empty), all
// channels, grey levels.
inline double mean_abs_difference(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  const cv::Scalar mean = cv::mean(difference, mask);
  return (mean[0] + mean[1] + mean[2]) / 3.0;
}

}  // namespace tistsl::stages::testing
