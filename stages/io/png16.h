// Disparity maps stored as scaled integers: KITTI's 16-bit PNG and the Middlebury 2003 ground
// truths (8-bit PNG or PGM).
//
// A stored value v means disparity v / scale pixels; v = 0 means unknown. KITTI uses scale 256 with
// 16-bit PNGs (0..255.996 px in steps of 1/256 px); Middlebury 2003 uses 8-bit files with scale 4
// (cones, teddy), 8 (venus) or 16 (tsukuba). All functions are thread-safe for distinct paths.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

// KITTI's disparity scale: stored value = disparity in pixels * 256.
constexpr double kKittiDisparityScale = 256.0;

// Reads an 8- or 16-bit single-channel image (any format OpenCV decodes: PNG, PGM, ...) as a
// CV_32FC1 disparity map, value / `scale` pixels; unknown pixels (stored 0) read as 0.
// Throws std::invalid_argument unless `scale` is finite and positive, std::runtime_error naming
// the file and the rule when it is missing, cannot be decoded, has more than one channel or
// another sample depth.
cv::Mat read_scaled_disparity(const std::string& path, double scale);

// Reads a KITTI disparity PNG: as read_scaled_disparity, but the file must hold 16-bit samples.
cv::Mat read_png16_disparity(const std::string& path, double scale = kKittiDisparityScale);

// Writes a CV_32FC1 disparity map (pixels) as a 16-bit single-channel PNG holding
// round(disparity * scale) (half away from zero), clamped to 65535, so at most 65535 / scale px.
// Non-positive and non-finite values (unknown, +inf included) are written as 0. As in the KITTI
// devkit, a positive disparity below 0.5 / scale rounds to 0 and so reads back as
// unknown. Written atomically (temporary file in the same directory, then rename). Throws
// std::invalid_argument for another type, an empty matrix or a bad `scale`, std::runtime_error
// naming the file when it cannot be written.
void write_png16_disparity(const std::string& path, const cv::Mat& disparity,
                           double scale = kKittiDisparityScale);

}  // namespace tistsl::stages
