// Image files decoded to 8-bit BGR: the one place that does it, for image folders, dataset file
// pairs, video frames and `predict`, so every reader converts alike and names the file alike.
//
// The conversion: alpha dropped, grey expanded, 16-bit samples scaled to 8 bits (value / 257,
// rounded); float and signed samples are rejected. All functions are stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

// True for the extensions image folders may hold (case-insensitive): png, jpg, jpeg, tif, tiff,
// bmp, ppm.
bool is_image_file(const std::string& path);

// Reads an image as CV_8UC3 BGR. Throws std::runtime_error("image 'X': ...") when the file is
// missing, empty, truncated or cannot be decoded, or holds float samples.
cv::Mat read_bgr_image(const std::string& path);

// The same conversion for an image already decoded (IMREAD_UNCHANGED or a video frame); `path`
// names it in errors.
cv::Mat to_bgr8(const cv::Mat& image, const std::string& path);

}  // namespace tistsl::stages
