#include "stages/video/stack_layout.h"

#include <stdexcept>

#include "stages/io/size_text.h"

namespace tistsl::stages {

StackLayout parse_stack_layout(const std::string& text) {
  if (text == "top-bottom") return StackLayout::kTopBottom;
  if (text == "side-by-side") return StackLayout::kSideBySide;
  if (text == "none") return StackLayout::kNone;
  throw std::invalid_argument("layout must be top-bottom, side-by-side or none, got '" + text +
                              "'");
}

cv::Size stacked_view_size(cv::Size frame_size, StackLayout layout, const std::string& path) {
  const std::string video = "video '" + path + "': ";
  switch (layout) {
    case StackLayout::kTopBottom:
      if (frame_size.height % 2 != 0) {
        throw std::runtime_error(video + "top-bottom stacked frames need an even height, got " +
                                 size_text(frame_size));
      }
      return {frame_size.width, frame_size.height / 2};
    case StackLayout::kSideBySide:
      if (frame_size.width % 2 != 0) {
        throw std::runtime_error(video + "side-by-side stacked frames need an even width, got " +
                                 size_text(frame_size));
      }
      return {frame_size.width / 2, frame_size.height};
    case StackLayout::kNone:
      break;
  }
  throw std::runtime_error(video +
                           "one video holds both views: pass --layout top-bottom or side-by-side");
}

void split_stacked(const cv::Mat& frame, StackLayout layout, cv::Mat& left, cv::Mat& right) {
  if (layout == StackLayout::kTopBottom) {
    const int half = frame.rows / 2;
    left = frame.rowRange(0, half).clone();
    right = frame.rowRange(half, 2 * half).clone();
  } else if (layout == StackLayout::kSideBySide) {
    const int half = frame.cols / 2;
    left = frame.colRange(0, half).clone();
    right = frame.colRange(half, 2 * half).clone();
  } else {
    throw std::invalid_argument("split_stacked: layout must be top-bottom or side-by-side");
  }
}

}  // namespace tistsl::stages
