#include "stages/geometry/rectification.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "stages/io/size_text.h"

namespace tistsl::stages {

namespace {

std::string name_of(const StereoCalibration& calibration) {
  return calibration.source.empty() ? std::string("<in memory>") : calibration.source;
}

[[noreturn]] void fail(const StereoCalibration& calibration, const std::string& rule) {
  throw std::invalid_argument("calibration '" + name_of(calibration) + "': " + rule);
}

// Intrinsics calibrated at one resolution scale linearly to another of the same aspect ratio
// (a resized video); a different aspect ratio means a crop, which the calibration cannot describe.
cv::Mat scaled_intrinsics(const cv::Mat& K, const StereoCalibration& calibration, cv::Size size) {
  const cv::Size from = calibration.image_size;
  if (from.empty() || from == size) return K.clone();
  const double sx = static_cast<double>(size.width) / from.width;
  const double sy = static_cast<double>(size.height) / from.height;
  if (std::abs(sx / sy - 1.0) > 0.01) {
    fail(calibration, "calibrated for " + size_text(from) + " images but frames are " +
                          size_text(size) + " (another aspect ratio)");
  }
  cv::Mat scaled = K.clone();
  scaled.row(0) *= sx;
  scaled.row(1) *= sy;
  return scaled;
}

// Disparity is positive only when the right camera sits to the right: P2(0,3) = -f * B < 0.
void check_horizontal_rig(const StereoCalibration& calibration, const cv::Mat& P2) {
  const double tx = P2.at<double>(0, 3);
  const double ty = P2.at<double>(1, 3);
  if (std::abs(ty) > std::abs(tx)) {
    fail(calibration,
         "the baseline is vertical (cameras one above the other); only "
         "left/right rigs are supported");
  }
  if (tx >= 0) {
    fail(calibration, "the right camera is to the left of the left camera (T[0] = " +
                          std::to_string(calibration.T.at<double>(0)) +
                          " must be negative); swap left and right");
  }
}

}  // namespace

Rectifier::Rectifier(const StereoCalibration& calibration, cv::Size image_size,
                     const RectifyOptions& options)
    : size_(image_size) {
  validate_calibration(calibration, name_of(calibration));
  if (image_size.width <= 0 || image_size.height <= 0) {
    fail(calibration, "image size must be positive, got " + size_text(image_size));
  }
  if (!(options.alpha == -1.0 || (options.alpha >= 0.0 && options.alpha <= 1.0))) {
    throw std::invalid_argument("rectify alpha must be in [0, 1] or -1, got " +
                                std::to_string(options.alpha));
  }
  const cv::Mat K1 = scaled_intrinsics(calibration.K1, calibration, image_size);
  const cv::Mat K2 = scaled_intrinsics(calibration.K2, calibration, image_size);
  const int flags = options.zero_disparity ? cv::CALIB_ZERO_DISPARITY : 0;
  cv::stereoRectify(K1, calibration.D1, K2, calibration.D2, image_size, calibration.R,
                    calibration.T, R1_, R2_, P1_, P2_, Q_, flags, options.alpha, image_size);
  check_horizontal_rig(calibration, P2_);
  cv::initUndistortRectifyMap(K1, calibration.D1, R1_, P1_, image_size, CV_32FC1, map1x_, map1y_);
  cv::initUndistortRectifyMap(K2, calibration.D2, R2_, P2_, image_size, CV_32FC1, map2x_, map2y_);
}

void Rectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_out,
                        cv::Mat& right_out) const {
  if (left.size() != size_ || right.size() != size_) {
    throw std::invalid_argument("rectify: frames are " + size_text(left.size()) + " and " +
                                size_text(right.size()) + " but the rectifier was built for " +
                                size_text(size_));
  }
  cv::remap(left, left_out, map1x_, map1y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, right_out, map2x_, map2y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

StereoGeometry Rectifier::geometry() const {
  StereoGeometry geometry;
  geometry.focal_px = P1_.at<double>(0, 0);
  geometry.baseline = std::abs(P2_.at<double>(0, 3) / P2_.at<double>(0, 0));
  geometry.Q = Q_.clone();
  return geometry;
}

StereoCalibration Rectifier::rectified_calibration() const {
  StereoCalibration rectified;
  rectified.K1 = P1_(cv::Rect(0, 0, 3, 3)).clone();
  rectified.K2 = P2_(cv::Rect(0, 0, 3, 3)).clone();
  rectified.D1 = cv::Mat::zeros(1, 5, CV_64F);
  rectified.D2 = cv::Mat::zeros(1, 5, CV_64F);
  rectified.R = cv::Mat::eye(3, 3, CV_64F);
  rectified.T = (cv::Mat_<double>(3, 1) << P2_.at<double>(0, 3) / P2_.at<double>(0, 0), 0, 0);
  rectified.image_size = size_;
  return rectified;
}

StereoGeometry rectified_geometry(const StereoCalibration& calibration) {
  if (!is_rectified(calibration)) fail(calibration, "is not rectified (R = I, D = 0, K1 = K2)");
  const double tx = calibration.T.at<double>(0);
  if (tx >= 0) fail(calibration, "T[0] must be negative (right camera to the right)");
  const double f = calibration.K1.at<double>(0, 0);
  const double cx = calibration.K1.at<double>(0, 2);
  const double cy = calibration.K1.at<double>(1, 2);
  StereoGeometry geometry;
  geometry.focal_px = f;
  geometry.baseline = -tx;
  geometry.Q =
      (cv::Mat_<double>(4, 4) << 1, 0, 0, -cx, 0, 1, 0, -cy, 0, 0, 0, f, 0, 0, -1.0 / tx, 0);
  return geometry;
}

}  // namespace tistsl::stages
