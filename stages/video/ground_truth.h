// Ground-truth files beside a stereo video directory: `disparity/` and `flow/`, matched to frames
// by file stem. Stateless functions, thread-safe.
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

// Stem -> path of the ground-truth files in `folder` with one of `extensions` (lower case, with
// the dot, in order of preference when one stem has several). Empty when the folder is absent.
std::map<std::string, std::string> index_ground_truth(
    const std::string& folder, std::initializer_list<const char*> extensions);

// Reads a disparity ground truth as CV_32FC1 pixels: `.pfm` (1 channel), `.png` (KITTI PNG16,
// value / 256) or `.tif`/`.tiff` (float32, 1 channel). NaN, inf and negative values become 0
// (unknown). Throws std::runtime_error naming the file and the rule when it cannot be read or has
// more than one channel.
cv::Mat read_disparity_ground_truth(const std::string& path);

// Reads `.flo` optical flow as CV_32FC2 (u, v) pixels; NaN, inf and Middlebury's unknown marker
// (|value| > 1e9) become 0. Throws std::runtime_error naming the file as read_flo does.
cv::Mat read_flow_ground_truth(const std::string& path);

}  // namespace tistsl::stages
