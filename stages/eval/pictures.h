// Pictures for evaluation reports, all BGR uint8 (CV_8UC3):
// - temporal profiles as in the paper's Fig. 3: one image row (or column) of every frame stacked
//   over time, for the left video and for each method's disparity (colourised with one fixed range,
//   OpenCV's Jet map, stages/io/disparity_color.h), with the slice marked on a left frame;
// - error maps |d - g| against ground truth, unknown ground truth black;
// - line plots of per-frame values (TEPE, EPE), drawn with OpenCV.
// All functions are stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace tistsl::stages {

enum class ProfileAxis { kRow, kColumn };

struct ProfileLine {
  ProfileAxis axis = ProfileAxis::kRow;
  int index = -1;  // row (or column) index; -1 = the middle one
};

// The index `line` denotes in an image of `size`. Throws std::invalid_argument when it lies
// outside.
int resolve_profile_index(const ProfileLine& line, cv::Size size);

// Stacks the chosen row (column) of every frame over time, each time step `repeat` pixels thick:
// a row profile is (T * repeat) x W with time running down, a column profile H x (T * repeat)
// with time running right. Frames must share size and type (any type). Throws
// std::invalid_argument for no frame, differing frames, repeat < 1 or a line outside.
cv::Mat temporal_profile(const std::vector<cv::Mat>& frames, const ProfileLine& line,
                         int repeat = 1);

// A copy of a BGR (or grey) image with the profile line drawn in green, 1 pixel wide.
cv::Mat mark_profile_line(const cv::Mat& image, const ProfileLine& line);

// Colourises a CV_32FC1 map of |d - g| (see error_map) over [0, max_error] px with OpenCV's Jet
// map; pixels whose ground truth is unknown (outside min < g < max, as CODD) are black.
// Throws std::invalid_argument unless prediction and ground truth are CV_32FC1 of one size and
// max_error > 0.
cv::Mat error_map(const cv::Mat& prediction, const cv::Mat& ground_truth, float max_error = 5.0f,
                  float min_disparity = 1.0f, float max_disparity = 210.0f);

struct PlotSeries {
  std::string label;
  std::vector<double> y;  // y[i] is plotted at x = x_offset + i; NaN leaves a gap
  cv::Scalar color = cv::Scalar(200, 80, 0);  // BGR
};

struct PlotOptions {
  std::string title;
  std::string x_label = "frame";
  std::string y_label;
  cv::Size size = cv::Size(640, 320);  // whole picture, px
  double x_offset = 0.0;               // x of the first value (e.g. 1 for pair curves)
};

// A line plot on white with axes, min/max tick labels, one polyline and marker per series and a
// legend. Throws std::invalid_argument for no series, a size under 160x120, or when no value is
// finite.
cv::Mat line_plot(const std::vector<PlotSeries>& series, const PlotOptions& options);

// A distinct colour for series number i (BGR), cycling through a small palette.
cv::Scalar series_color(std::size_t i);

}  // namespace tistsl::stages
