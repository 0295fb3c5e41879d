// How one video holds both views of a stereo pair, and splitting its frames. Needs nothing of
// the decoders, so that pair_source.h, stereo_directory.h and their users include only this for
// StackLayout. All functions are stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

// How one video holds both views.
enum class StackLayout {
  kNone,        // not stacked (two videos or two folders)
  kTopBottom,   // left in the top half, right in the bottom half (SCARED rgb.mp4)
  kSideBySide,  // left in the left half, right in the right half
};

// "top-bottom" -> kTopBottom, "side-by-side" -> kSideBySide, "none" -> kNone; throws
// std::invalid_argument naming the accepted values otherwise.
StackLayout parse_stack_layout(const std::string& text);

// Size of one view of a stacked frame of `frame_size`. Throws std::runtime_error naming `path`
// for kNone, or when the stacked dimension is odd.
cv::Size stacked_view_size(cv::Size frame_size, StackLayout layout, const std::string& path);

// Splits a stacked frame into its two views (deep copies, so they outlive the frame).
void split_stacked(const cv::Mat& frame, StackLayout layout, cv::Mat& left, cv::Mat& right);

}  // namespace tistsl::stages
