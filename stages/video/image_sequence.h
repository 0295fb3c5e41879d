// Image folders as frame sequences: listing in natural order and decoding to 8-bit BGR.
// All functions are stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace tistsl::stages {

// Natural order: digit runs compare by value, so "img2" < "img10" and "a9b" < "a10b"; equal values
// with more leading zeros come later; other characters compare as bytes.
bool natural_less(const std::string& a, const std::string& b);

// True for the extensions image folders may hold (case-insensitive): png, jpg, jpeg, tif, tiff,
// bmp, ppm.
bool is_image_file(const std::string& path);

// The image files of `folder` (full paths, hidden files skipped) in natural order of their names.
// Throws std::runtime_error("image folder 'X': ...") when it is missing, not a folder or holds no
// image files.
std::vector<std::string> list_image_files(const std::string& folder);

// Reads an image as CV_8UC3 BGR: alpha dropped, grey expanded, 16-bit samples scaled to 8 bits
// (value / 257, rounded). Throws std::runtime_error("image 'X': ...") when the file is missing,
// empty, truncated or cannot be decoded, or holds float samples.
cv::Mat read_bgr_image(const std::string& path);

// The same conversion for an image already decoded (IMREAD_UNCHANGED or a video frame); `path`
// names it in errors.
cv::Mat to_bgr8(const cv::Mat& image, const std::string& path);

}  // namespace tistsl::stages
