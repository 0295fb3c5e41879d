// "WxH" of an image size or a matrix, as every error message about sizes writes it.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

inline std::string size_text(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

inline std::string size_text(const cv::Mat& matrix) { return size_text(matrix.size()); }

}  // namespace tistsl::stages
