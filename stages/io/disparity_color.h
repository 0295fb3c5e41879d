// Colour images of disparity maps for the `vis/` outputs, and an atomic PNG writer.
//
// A sequence is coloured with one fixed range (from disparity_range on a reference frame, or
// given by the user), so that the same colour means the same disparity in every frame.
// All functions are stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

namespace tistsl::stages {

// Maps a CV_32FC1 disparity map to a CV_8UC3 BGR image with an OpenCV colormap: `min_disp` takes
// the colormap's first colour, `max_disp` its last, values outside are clamped. Unknown pixels
// (disparity <= 0, NaN or inf) are black. Throws std::invalid_argument unless the input is
// non-empty CV_32FC1 and both bounds are finite with max_disp > min_disp.
cv::Mat colorize_disparity(const cv::Mat& disparity_f32, float min_disp, float max_disp,
                           int colormap = cv::COLORMAP_JET);

// A robust colour range for a CV_32FC1 disparity map: the 1st and 99th percentiles of its valid
// (finite, > 0) pixels, by nearest rank. When these coincide (a constant map) the range is widened
// to [value - 0.5, value + 0.5] so it stays usable; {0, 1} when no pixel is valid.
std::pair<float, float> disparity_range(const cv::Mat& disparity_f32);

// Writes `image` as PNG through a temporary file in the same directory renamed into place, so
// `path` never holds a half-written file. Throws std::runtime_error("PNG 'PATH': ...") when
// encoding or writing fails.
void write_png_atomic(const std::string& path, const cv::Mat& image);

}  // namespace tistsl::stages
