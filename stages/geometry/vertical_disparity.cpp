#include "stages/geometry/vertical_disparity.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace tistsl::stages {

namespace {

cv::Mat to_grey(const cv::Mat& image, const char* side) {
  if (image.empty() || image.depth() != CV_8U) {
    throw std::invalid_argument(std::string("vertical disparity check: the ") + side +
                                " image must be a non-empty 8-bit image");
  }
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

using Matches = FeatureMatches;

Matches ratio_matches(const cv::Mat& left, const cv::Mat& right,
                      const VerticalDisparityOptions& options) {
  cv::Ptr<cv::ORB> orb = cv::ORB::create(options.max_features);
  std::vector<cv::KeyPoint> keys_left, keys_right;
  cv::Mat desc_left, desc_right;
  orb->detectAndCompute(left, cv::noArray(), keys_left, desc_left);
  orb->detectAndCompute(right, cv::noArray(), keys_right, desc_right);
  Matches matches;
  if (desc_left.rows < 2 || desc_right.rows < 2) return matches;
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(desc_left, desc_right, knn, 2);
  for (const auto& pair : knn) {
    if (pair.size() < 2 || pair[0].distance >= options.ratio * pair[1].distance) continue;
    matches.left.push_back(keys_left[pair[0].queryIdx].pt);
    matches.right.push_back(keys_right[pair[0].trainIdx].pt);
  }
  return matches;
}

}  // namespace

FeatureMatches match_features(const cv::Mat& left, const cv::Mat& right,
                              const VerticalDisparityOptions& options) {
  const Matches matches = ratio_matches(to_grey(left, "left"), to_grey(right, "right"), options);
  if (matches.left.size() < 8) return {matches.left, matches.right};
  std::vector<uchar> inlier;
  const cv::Mat F = cv::findFundamentalMat(matches.left, matches.right, cv::FM_RANSAC,
                                           options.ransac_px, 0.999, inlier);
  if (F.empty() || inlier.size() != matches.left.size()) return {matches.left, matches.right};
  FeatureMatches kept;
  for (std::size_t i = 0; i < matches.left.size(); ++i) {
    if (!inlier[i]) continue;
    kept.left.push_back(matches.left[i]);
    kept.right.push_back(matches.right[i]);
  }
  return kept;
}

VerticalDisparity measure_vertical_disparity(const cv::Mat& left, const cv::Mat& right,
                                             const VerticalDisparityOptions& options) {
  const FeatureMatches matches = match_features(left, right, options);
  std::vector<double> dy, dx;
  for (std::size_t i = 0; i < matches.left.size(); ++i) {
    dy.push_back(std::abs(matches.right[i].y - matches.left[i].y));
    dx.push_back(matches.left[i].x - matches.right[i].x);
  }
  VerticalDisparity result;
  result.matches = dy.size();
  if (dy.empty()) return result;
  double sum = 0.0;
  for (double value : dy) sum += value;
  result.mean_abs_dy = sum / static_cast<double>(dy.size());
  result.median_abs_dy = median_of(dy);
  result.median_dx = median_of(dx);
  return result;
}

std::string describe(const VerticalDisparity& measured) {
  char text[160];
  std::snprintf(text, sizeof(text), "%zu matches, median |dy| %.2f px, mean |dy| %.2f px",
                measured.matches, measured.median_abs_dy, measured.mean_abs_dy);
  return text;
}

std::string vertical_disparity_warning(const VerticalDisparity& measured, const std::string& what,
                                       double threshold_px, std::size_t min_matches) {
  if (measured.matches < min_matches) {
    return "note: " + what + ": too few feature matches (" + std::to_string(measured.matches) +
           ") to check that the pair is rectified";
  }
  if (measured.median_abs_dy <= threshold_px) return {};
  char limit[32];
  std::snprintf(limit, sizeof(limit), "%.1f", threshold_px);
  return "warning: " + what + " does not look rectified: " + describe(measured) + " (above " +
         limit + " px); pass a calibration file or check the left/right order";
}

}  // namespace tistsl::stages
