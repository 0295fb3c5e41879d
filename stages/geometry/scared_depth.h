// SCARED keyframe ground truth: the XYZ point map of the raw release turned into rectified left
// disparity.
//
// SCARED's `left_depth_map.tiff` (and the per-frame `scene_points*.tiff`) holds, per pixel of the
// UNRECTIFIED left image, the 3-D point seen there: float32 X, Y, Z in millimetres in the
// unrectified left camera frame, NaN where unknown. The file stores the samples in X, Y, Z order;
// OpenCV (and so read_float_tiff, which keeps OpenCV's order) returns them reversed, Z in channel
// 0. read_scared_point_map() undoes that, so everything here uses X, Y, Z channel order.
//
// Conversion (scared_points_to_disparity): each known point p is rotated into the rectified left
// frame, q = R1 p, and projected with P1 (left) and P2 (right); its disparity x_left - x_right is
// written at the left projection rounded to the nearest pixel. When several points land on one
// pixel the nearest (smallest rectified Z) wins. Pixels no point lands on are 0 (unknown); with a
// rotation the forward projection leaves such holes, as in SCARED's own evaluation.
// All functions are stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "stages/geometry/rectification.h"

namespace tistsl::stages {

// Reads a SCARED point-map TIFF as CV_32FC3 with channels X, Y, Z (mm), NaN kept. Throws
// std::runtime_error naming the file and the rule when it is missing, not a float TIFF or does not
// have 3 channels.
cv::Mat read_scared_point_map(const std::string& path);

// CV_32FC3 points (X, Y, Z, unrectified left camera; NaN, inf or Z <= 0 unknown) -> CV_32FC1
// rectified left disparity of `size` in pixels, 0 = unknown. R1: 3x3, P1 and P2: 3x4 (any float
// type), as cv::stereoRectify returns them. Points behind the rectified camera, landing outside
// `size`, or with disparity <= 0 are dropped. Throws std::invalid_argument for another point type,
// an empty map, matrices of the wrong shape or not finite, or an empty size.
cv::Mat scared_points_to_disparity(const cv::Mat& xyz, const cv::Mat& R1, const cv::Mat& P1,
                                   const cv::Mat& P2, cv::Size size);

// The same with the rectifier's R1, P1, P2 and size.
cv::Mat scared_points_to_disparity(const cv::Mat& xyz, const Rectifier& rectifier);

}  // namespace tistsl::stages
