// Stereo rectification: cv::stereoRectify once per sequence, then one cv::remap per frame.
//
// Rectified frames follow the project's conventions (ARCHITECTURE.md section 2): rows aligned,
// disparity positive and left-referenced, focal length in pixels and baseline in the units of the
// calibration's T.
#pragma once

#include <opencv2/core.hpp>

#include "stages/geometry/calibration.h"
#include "stages/geometry/depth.h"

namespace tistsl::stages {

struct RectifyOptions {
  double alpha =
      0.0;  // cv::stereoRectify alpha: 0 = only valid pixels, 1 = all, -1 = OpenCV default
  bool zero_disparity =
      true;  // CALIB_ZERO_DISPARITY: principal points equal, so disparity = x_l - x_r
};

// Rectifies frames of one stereo camera. The maps are computed once in the constructor;
// rectify() is const and thread-safe (several threads may rectify with one Rectifier).
class Rectifier {
 public:
  // `image_size` is the size of the frames that will be rectified (and of the output). When the
  // calibration carries an image size that differs, the intrinsics are scaled to `image_size`.
  // Throws std::invalid_argument naming the calibration's source and the rule for a bad
  // calibration, an empty size, or alpha outside [0, 1] other than -1.
  Rectifier(const StereoCalibration& calibration, cv::Size image_size,
            const RectifyOptions& options = {});

  // Remaps a pair (any type cv::remap takes, usually CV_8UC3) with bilinear interpolation; pixels
  // that fall outside the input are black. Throws std::invalid_argument unless both images have
  // the Rectifier's size.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_out,
               cv::Mat& right_out) const;

  const cv::Mat& R1() const { return R1_; }  // 3x3 CV_64F rotation, left camera -> rectified
  const cv::Mat& R2() const { return R2_; }  // 3x3 CV_64F rotation, right camera -> rectified
  const cv::Mat& P1() const { return P1_; }  // 3x4 CV_64F projection of the rectified left camera
  const cv::Mat& P2() const { return P2_; }  // 3x4 CV_64F, P2(0,3) = -f * baseline
  const cv::Mat& Q() const { return Q_; }    // 4x4 CV_64F disparity-to-depth matrix
  cv::Size size() const { return size_; }    // input and output frame size
  // Rectified geometry: f = P1(0,0), baseline = |P2(0,3) / P2(0,0)| in the units of T, Q, "mm".
  StereoGeometry geometry() const;
  // The rectified cameras as a calibration for which is_rectified() holds: K1 = K2 = P1[:3,:3],
  // D = 0, R = I, T = (P2(0,3) / P2(0,0), 0, 0), image_size = size().
  StereoCalibration rectified_calibration() const;

 private:
  cv::Size size_;
  cv::Mat R1_, R2_, P1_, P2_, Q_;
  cv::Mat map1x_, map1y_, map2x_, map2y_;  // CV_32FC1 remap tables
};

// The geometry of a calibration for which is_rectified() holds, as Rectifier::geometry() would
// report for frames used as they are: f = K1(0,0), baseline = |T(0)|, Q for principal point
// (K1(0,2), K1(1,2)). Throws std::invalid_argument naming calibration.source unless
// is_rectified(calibration) and T(0) < 0 (right camera to the right of the left one).
StereoGeometry rectified_geometry(const StereoCalibration& calibration);

}  // namespace tistsl::stages
