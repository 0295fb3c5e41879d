// Portable FloatMap (PFM) files: the lossless format for disparity and depth maps.
//
// A PFM file is a three-line ASCII header (`Pf` or `PF`, `WIDTH HEIGHT`, `SCALE`) followed by
// raw 32-bit floats, rows stored from the bottom of the image to the top. A negative scale means
// little-endian data, a positive one big-endian. All functions are thread-safe for distinct paths.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace tistsl::stages {

// Reads a PFM file into a CV_32FC1 (`Pf`) or CV_32FC3 (`PF`) matrix whose rows run top to bottom.
// Three-channel files keep the file's channel order, which by the format's definition is RGB (not
// OpenCV's BGR). Values are kept as stored: +inf (Scene Flow's "no disparity") stays inf.
// The header may carry any whitespace around its fields; the scale's magnitude is ignored.
// Throws std::runtime_error naming the file and the rule on a bad magic, missing or bad header
// fields, sizes that are not positive or exceed 1e5 per side, or truncated data.
cv::Mat read_pfm(const std::string& path);

// The same as read_pfm on the bytes of a PFM file held in memory; `name` (the file's path or any
// label) names the input in the errors, which are read_pfm's.
cv::Mat parse_pfm(std::string_view bytes, const std::string& name);

// Writes a CV_32FC1 or CV_32FC3 matrix (channels in RGB order, as read_pfm returns them) as a
// little-endian PFM (scale -1, rows bottom to top). The file is written under a temporary name in
// the same directory and renamed into place, so `path` never holds a half-written file.
// Throws std::invalid_argument for another type or an empty matrix, std::runtime_error when the
// file cannot be written.
void write_pfm(const std::string& path, const cv::Mat& image);

}  // namespace tistsl::stages
