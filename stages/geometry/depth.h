// Disparity, depth and 3-D points of a rectified stereo pair.
//
// Conventions (ARCHITECTURE.md section 2): disparity in pixels, positive, left-referenced (left x
// matches right x - d); depth in the units of the baseline (millimetres for SCARED and Hamlyn),
// depth = focal_px * baseline / disparity. Unknown is any value <= 0, NaN or inf on input; depth
// and disparity maps mark unknown with 0, 3-D point maps with NaN. All functions are stateless
// and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "stages/io/ply.h"

namespace tistsl::stages {

// The geometry of a rectified pair, as saved with outputs.
struct StereoGeometry {
  double focal_px = 0.0;     // rectified focal length, pixels
  double baseline = 0.0;     // distance between the two camera centres, in `units`
  cv::Mat Q;                 // 4x4 CV_64F disparity-to-depth matrix, as cv::stereoRectify returns
  std::string units = "mm";  // units of the baseline, of depth and of 3-D points
};

// CV_32FC1 disparity (pixels) -> CV_32FC1 depth (units of `baseline`), unknown -> 0. Throws
// std::invalid_argument for another type, an empty matrix, or a focal length or baseline that is
// not finite and positive.
cv::Mat disparity_to_depth(const cv::Mat& disparity, double focal_px, double baseline);

// CV_32FC1 depth -> CV_32FC1 disparity (pixels), the inverse of disparity_to_depth; unknown -> 0.
// Throws as disparity_to_depth.
cv::Mat depth_to_disparity(const cv::Mat& depth, double focal_px, double baseline);

// CV_32FC1 disparity -> CV_32FC3 (X, Y, Z) per pixel with cv::reprojectImageTo3D, in the units of
// Q: [X Y Z W]^T = Q [x y d 1]^T, point = (X/W, Y/W, Z/W). Z is positive in front of the camera
// when Q(3,2) > 0, as cv::stereoRectify gives for a right camera to the right of the left one.
// Pixels with unknown disparity, or whose point is not finite, are (NaN, NaN, NaN). Throws
// std::invalid_argument for another disparity type, an empty matrix or a Q that is not a finite
// 4x4 CV_32FC1 / CV_64FC1 matrix.
cv::Mat reproject_to_3d(const cv::Mat& disparity, const cv::Mat& Q);

// f = Q(2,3), baseline = 1 / |Q(3,2)|, Q kept (as CV_64F); units "mm". Throws
// std::invalid_argument unless Q is a finite 4x4 matrix with Q(2,3) > 0 and Q(3,2) != 0.
StereoGeometry geometry_from_q(const cv::Mat& Q);

// Reads a SCARED `reprojection_data/*.json` file (`{"reprojection-matrix": [[4 numbers] x 4]}`,
// millimetres) into its geometry. Throws std::runtime_error naming the file and the rule when it
// is missing, not JSON, lacks the key, has another shape or a Q that geometry_from_q rejects.
StereoGeometry read_scared_reprojection(const std::string& path);

// One point per pixel of known disparity with a finite reprojection (see reproject_to_3d), in row
// order, coloured from `left_bgr` (CV_8UC3, same size) and, when `confidence` is given (CV_32FC1,
// same size), carrying its value. Throws std::invalid_argument for other types or sizes, or as
// reproject_to_3d.
PointCloud disparity_to_point_cloud(const cv::Mat& disparity, const cv::Mat& left_bgr,
                                    const cv::Mat& Q, const cv::Mat* confidence = nullptr);

// disparity_to_point_cloud written with write_ply (binary, atomic).
void write_point_cloud(const std::string& path, const cv::Mat& disparity, const cv::Mat& left_bgr,
                       const cv::Mat& Q, const cv::Mat* confidence = nullptr);

}  // namespace tistsl::stages
