// Middlebury `.flo` optical flow files.
//
// Layout, all little-endian: float32 magic 202021.25 (the bytes "PIEH"), int32 width, int32 height,
// then width * height (u, v) float32 pairs, rows from top to bottom. u is the horizontal and v the
// vertical displacement in pixels: pixel (x, y) moves to (x + u, y + v). Middlebury marks unknown
// flow with |u| or |v| > 1e9; values are kept as stored. Thread-safe for distinct paths.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace tistsl::stages {

// Reads a `.flo` file as a CV_32FC2 matrix, channel 0 = u, channel 1 = v. Throws
// std::runtime_error naming the file and the rule on a bad magic, a header shorter than 12 bytes,
// sizes that are not positive or exceed 1e5 per side, truncated data or trailing bytes.
cv::Mat read_flo(const std::string& path);

// The same as read_flo on the bytes of a `.flo` file held in memory; `name` (the file's path or
// any label) names the input in the errors, which are read_flo's.
cv::Mat parse_flo(std::string_view bytes, const std::string& name);

// Writes a CV_32FC2 (u, v) matrix as `.flo`, atomically (temporary file in the same directory,
// then rename). Throws std::invalid_argument for another type or an empty matrix,
// std::runtime_error naming the file when it cannot be written.
void write_flo(const std::string& path, const cv::Mat& flow);

}  // namespace tistsl::stages
