#include "stages/eval/pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "stages/eval/disparity_metrics.h"

namespace tistsl::stages {

namespace {

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrey(170, 170, 170);

std::string format_tick(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return text;
}

void draw_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale = 0.4) {
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, 1, cv::LINE_AA);
}

struct Range {
  double low = 0.0, high = 1.0;
  double span() const { return high - low; }
};

Range value_range(const std::vector<PlotSeries>& series) {
  Range range{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const PlotSeries& s : series) {
    for (const double y : s.y) {
      if (!std::isfinite(y)) continue;
      range.low = std::min(range.low, y);
      range.high = std::max(range.high, y);
    }
  }
  if (!std::isfinite(range.low)) throw std::invalid_argument("line plot: no finite value");
  if (range.high - range.low < 1e-12) {
    range.low -= 0.5;
    range.high += 0.5;
  }
  return range;
}

// Plot area border, title, axis labels and the min/max ticks.
void draw_frame(cv::Mat& image, const cv::Rect& area, const Range& x_range, const Range& y_range,
                const PlotOptions& options) {
  const int bottom = area.y + area.height;
  cv::rectangle(image, area, kGrey, 1);
  draw_text(image, options.title, {area.x, 18}, 0.5);
  draw_text(image, format_tick(y_range.high), {4, area.y + 4});
  draw_text(image, format_tick(y_range.low), {4, bottom});
  draw_text(image, options.y_label, {4, area.y + area.height / 2});
  draw_text(image, format_tick(x_range.low), {area.x, bottom + 16});
  draw_text(image, format_tick(x_range.high), {area.x + area.width - 16, bottom + 16});
  draw_text(image, options.x_label, {area.x + area.width / 2 - 16, bottom + 32});
}

}  // namespace

int resolve_profile_index(const ProfileLine& line, cv::Size size) {
  const int extent = line.axis == ProfileAxis::kRow ? size.height : size.width;
  const int index = line.index < 0 ? extent / 2 : line.index;
  if (line.index < -1 || index >= extent) {
    throw std::invalid_argument(
        std::string("profile ") + (line.axis == ProfileAxis::kRow ? "row " : "column ") +
        std::to_string(line.index) + " is outside 0.." + std::to_string(extent - 1));
  }
  return index;
}

cv::Mat temporal_profile(const std::vector<cv::Mat>& frames, const ProfileLine& line, int repeat) {
  if (frames.empty()) throw std::invalid_argument("temporal profile: no frame");
  if (repeat < 1) {
    throw std::invalid_argument("temporal profile: repeat must be >= 1, got " +
                                std::to_string(repeat));
  }
  const cv::Mat& first = frames.front();
  const int index = resolve_profile_index(line, first.size());
  const int steps = static_cast<int>(frames.size()) * repeat;
  const bool rows = line.axis == ProfileAxis::kRow;
  cv::Mat profile =
      rows ? cv::Mat(steps, first.cols, first.type()) : cv::Mat(first.rows, steps, first.type());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const cv::Mat& frame = frames[t];
    if (frame.size() != first.size() || frame.type() != first.type()) {
      throw std::invalid_argument("temporal profile: frame " + std::to_string(t) +
                                  " differs in size or type from frame 0");
    }
    const cv::Mat slice = rows ? frame.row(index) : frame.col(index);
    for (int k = 0; k < repeat; ++k) {
      const int step = static_cast<int>(t) * repeat + k;
      slice.copyTo(rows ? profile.row(step) : profile.col(step));
    }
  }
  return profile;
}

cv::Mat mark_profile_line(const cv::Mat& image, const ProfileLine& line) {
  cv::Mat marked;
  if (image.channels() == 1) {
    cv::cvtColor(image, marked, cv::COLOR_GRAY2BGR);
  } else {
    marked = image.clone();
  }
  const int index = resolve_profile_index(line, marked.size());
  const cv::Scalar green(0, 255, 0);
  if (line.axis == ProfileAxis::kRow) {
    cv::line(marked, {0, index}, {marked.cols - 1, index}, green, 1);
  } else {
    cv::line(marked, {index, 0}, {index, marked.rows - 1}, green, 1);
  }
  return marked;
}

cv::Mat error_map(const cv::Mat& prediction, const cv::Mat& ground_truth, float max_error,
                  float min_disparity, float max_disparity) {
  require_disparity_map(prediction, "prediction");
  require_disparity_map(ground_truth, "ground truth");
  if (prediction.size() != ground_truth.size()) {
    throw std::invalid_argument("error map: prediction and ground truth differ in size");
  }
  if (!(max_error > 0.0f)) {
    throw std::invalid_argument("error map: max error must be > 0, got " +
                                std::to_string(max_error));
  }
  cv::Mat levels(ground_truth.size(), CV_8UC1, cv::Scalar(0));
  cv::Mat known(ground_truth.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < ground_truth.rows; ++y) {
    for (int x = 0; x < ground_truth.cols; ++x) {
      const float g = ground_truth.at<float>(y, x);
      const float d = prediction.at<float>(y, x);
      if (!(g > min_disparity && g < max_disparity) || !std::isfinite(d)) continue;
      const float scaled = std::min(std::abs(d - g) / max_error, 1.0f) * 255.0f;
      levels.at<uchar>(y, x) = static_cast<uchar>(std::lround(scaled));
      known.at<uchar>(y, x) = 255;
    }
  }
  cv::Mat colored;
  cv::applyColorMap(levels, colored, cv::COLORMAP_JET);
  colored.setTo(kBlack, known == 0);
  return colored;
}

cv::Scalar series_color(std::size_t i) {
  static const cv::Scalar palette[] = {{200, 80, 0},  {0, 120, 255},  {40, 160, 40},
                                       {30, 30, 200}, {160, 60, 160}, {0, 160, 160}};
  return palette[i % (sizeof(palette) / sizeof(palette[0]))];
}

cv::Mat line_plot(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  if (series.empty()) throw std::invalid_argument("line plot: no series");
  if (options.size.width < 160 || options.size.height < 120) {
    throw std::invalid_argument("line plot: size must be at least 160x120");
  }
  const Range y_range = value_range(series);
  std::size_t longest = 1;
  for (const PlotSeries& s : series) longest = std::max(longest, s.y.size());
  const Range x_range{options.x_offset,
                      options.x_offset + std::max<double>(1.0, static_cast<double>(longest - 1))};
  cv::Mat image(options.size, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect area(64, 28, options.size.width - 64 - 16, options.size.height - 28 - 40);
  const auto to_pixel = [&](double x, double y) {
    return cv::Point(
        area.x + static_cast<int>(std::lround((x - x_range.low) / x_range.span() * area.width)),
        area.y + area.height -
            static_cast<int>(std::lround((y - y_range.low) / y_range.span() * area.height)));
  };
  draw_frame(image, area, x_range, y_range, options);
  for (std::size_t s = 0; s < series.size(); ++s) {
    const PlotSeries& current = series[s];
    for (std::size_t i = 0; i < current.y.size(); ++i) {
      if (!std::isfinite(current.y[i])) continue;
      const cv::Point point = to_pixel(options.x_offset + static_cast<double>(i), current.y[i]);
      cv::circle(image, point, 2, current.color, cv::FILLED, cv::LINE_AA);
      if (i > 0 && std::isfinite(current.y[i - 1])) {
        const cv::Point previous =
            to_pixel(options.x_offset + static_cast<double>(i - 1), current.y[i - 1]);
        cv::line(image, previous, point, current.color, 2, cv::LINE_AA);
      }
    }
    // Legend entries side by side in the top margin, right of the title.
    const cv::Point legend(area.x + area.width - 100 * static_cast<int>(series.size() - s), 14);
    cv::line(image, legend, legend + cv::Point(18, 0), current.color, 2, cv::LINE_AA);
    draw_text(image, current.label, legend + cv::Point(24, 4));
  }
  return image;
}

}  // namespace tistsl::stages
