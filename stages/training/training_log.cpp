#include "stages/training/training_log.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "stages/io/binary_file.h"
#include "stages/io/disparity_color.h"

namespace tistsl::stages {

namespace {

using nlohmann::json;

json optional_value(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

std::optional<double> optional_field(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  return it->get<double>();
}

struct Series {
  std::string name;
  cv::Scalar colour;
  std::vector<cv::Point2d> points;  // (step, value)
};

std::string short_number(double value) {
  std::ostringstream text;
  text << std::setprecision(3) << value;
  return text.str();
}

// The y range of every finite point, widened when flat.
std::pair<double, double> value_range(const std::vector<Series>& series) {
  double low = std::numeric_limits<double>::infinity();
  double high = -low;
  for (const Series& s : series) {
    for (const cv::Point2d& p : s.points) {
      if (!std::isfinite(p.y)) continue;
      low = std::min(low, p.y);
      high = std::max(high, p.y);
    }
  }
  if (!std::isfinite(low)) return {0.0, 1.0};
  if (high - low < 1e-12) return {low - 0.5, high + 0.5};
  return {low, high};
}

void draw_panel(cv::Mat& canvas, cv::Rect area, const std::string& title,
                std::vector<Series> series, bool log_y, double last_step) {
  const cv::Rect plot(area.x + 70, area.y + 30, area.width - 90, area.height - 60);
  cv::rectangle(canvas, plot, cv::Scalar::all(80), 1);
  cv::putText(canvas, title, {area.x + 70, area.y + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar::all(0), 1, cv::LINE_AA);
  if (log_y) {
    for (Series& s : series) {
      for (cv::Point2d& p : s.points) p.y = p.y > 0 ? std::log10(p.y) : NAN;
    }
  }
  const auto [low, high] = value_range(series);
  const auto label = [&](double v) { return short_number(log_y ? std::pow(10.0, v) : v); };
  cv::putText(canvas, label(high), {area.x + 2, plot.y + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar::all(0), 1, cv::LINE_AA);
  cv::putText(canvas, label(low), {area.x + 2, plot.br().y}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar::all(0), 1, cv::LINE_AA);
  cv::putText(canvas, "step " + short_number(last_step), {plot.br().x - 90, plot.br().y + 18},
              cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar::all(0), 1, cv::LINE_AA);
  const auto to_pixel = [&](const cv::Point2d& p) {
    const double fx = last_step > 1 ? (p.x - 1) / (last_step - 1) : 0.5;
    const double fy = (p.y - low) / (high - low);
    return cv::Point(plot.x + static_cast<int>(std::lround(fx * (plot.width - 1))),
                     plot.br().y - 1 - static_cast<int>(std::lround(fy * (plot.height - 1))));
  };
  int legend_x = plot.x + 5;
  for (const Series& s : series) {
    std::vector<cv::Point> line;
    for (const cv::Point2d& p : s.points) {
      if (std::isfinite(p.y)) line.push_back(to_pixel(p));
    }
    if (line.size() == 1) cv::circle(canvas, line[0], 2, s.colour, cv::FILLED);
    if (line.size() > 1) cv::polylines(canvas, line, false, s.colour, 1, cv::LINE_AA);
    cv::putText(canvas, s.name, {legend_x, plot.y + 15}, cv::FONT_HERSHEY_SIMPLEX, 0.4, s.colour, 1,
                cv::LINE_AA);
    legend_x += 12 + 8 * static_cast<int>(s.name.size());
  }
}

template <typename Get>
Series series_of(const std::vector<StepRecord>& records, const std::string& name, cv::Scalar colour,
                 Get get) {
  Series s{name, colour, {}};
  for (const StepRecord& r : records) {
    const std::optional<double> value = get(r);
    if (value) s.points.emplace_back(static_cast<double>(r.step), *value);
  }
  return s;
}

}  // namespace

std::string to_json_line(const StepRecord& r) {
  json line = {{"step", r.step},
               {"loss", r.loss},
               {"image_loss", r.image_loss},
               {"video_loss", r.video_loss},
               {"lr", r.lr},
               {"confidence", optional_value(r.confidence)},
               {"epe", optional_value(r.epe)},
               {"grad_norm", r.grad_norm},
               {"grad_norms", r.grad_norms},
               {"pairs_per_s", r.pairs_per_second},
               {"seconds", r.seconds}};
  if (r.keyframe_loss) line["keyframe_loss"] = *r.keyframe_loss;
  return line.dump();
}

StepRecord parse_json_line(const std::string& line, const std::string& source) {
  try {
    const json object = json::parse(line);
    StepRecord r;
    r.step = object.at("step").get<int64_t>();
    r.loss = object.at("loss").get<double>();
    r.image_loss = object.at("image_loss").get<double>();
    r.video_loss = object.at("video_loss").get<double>();
    r.keyframe_loss = optional_field(object, "keyframe_loss");
    r.lr = object.at("lr").get<double>();
    r.confidence = optional_field(object, "confidence");
    r.epe = optional_field(object, "epe");
    r.grad_norm = object.at("grad_norm").get<double>();
    // Absent in logs of earlier builds.
    if (object.contains("grad_norms")) {
      r.grad_norms = object.at("grad_norms").get<std::map<std::string, double>>();
    }
    r.pairs_per_second = object.at("pairs_per_s").get<double>();
    r.seconds = object.at("seconds").get<double>();
    return r;
  } catch (const json::exception& error) {
    throw std::runtime_error("training log " + source + ": not a step record (" + error.what() +
                             ")");
  }
}

std::vector<StepRecord> read_training_log(const std::string& path) {
  std::ifstream in(path);
  std::vector<StepRecord> records;
  if (!in) return records;
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    try {
      records.push_back(parse_json_line(lines[i], "'" + path + "' line " + std::to_string(i + 1)));
    } catch (const std::runtime_error&) {
      if (i + 1 < lines.size()) throw;  // only the last line may be torn
    }
  }
  return records;
}

TrainingLog::TrainingLog(const std::string& path, int64_t keep_until) : path_(path) {
  if (keep_until > 0) {
    for (const StepRecord& r : read_training_log(path)) {
      if (r.step <= keep_until) records_.push_back(r);
    }
  }
  std::string kept;
  for (const StepRecord& r : records_) kept += to_json_line(r) + "\n";
  write_binary_file_atomic(path, "training log", kept.data(), kept.size());
  out_.open(path, std::ios::app);
  if (!out_) throw std::runtime_error("training log '" + path + "': cannot open for appending");
}

void TrainingLog::append(const StepRecord& record) {
  out_ << to_json_line(record) << "\n";
  out_.flush();
  if (!out_) throw std::runtime_error("training log '" + path_ + "': cannot write");
  records_.push_back(record);
}

cv::Mat plot_training_curves(const std::vector<StepRecord>& records, cv::Size size) {
  cv::Mat canvas(size, CV_8UC3, cv::Scalar::all(255));
  if (records.empty()) {
    cv::putText(canvas, "no training steps logged", {20, size.height / 2}, cv::FONT_HERSHEY_SIMPLEX,
                0.7, cv::Scalar::all(0), 1, cv::LINE_AA);
    return canvas;
  }
  const double last = static_cast<double>(records.back().step);
  const int w = size.width / 2;
  const int h = size.height / 2;
  const cv::Scalar blue(200, 80, 0), red(0, 0, 200), green(0, 150, 0), orange(0, 140, 255);
  using R = StepRecord;
  draw_panel(
      canvas, {0, 0, w, h}, "loss (log scale)",
      {series_of(records, "total", blue, [](const R& r) { return std::optional(r.loss); }),
       series_of(records, "image", red, [](const R& r) { return std::optional(r.image_loss); }),
       series_of(records, "video", green, [](const R& r) { return std::optional(r.video_loss); }),
       series_of(records, "keyframe", orange, [](const R& r) { return r.keyframe_loss; })},
      true, last);
  draw_panel(canvas, {w, 0, w, h}, "learning rate",
             {series_of(records, "lr", blue, [](const R& r) { return std::optional(r.lr); })},
             false, last);
  const bool has_confidence = std::any_of(records.begin(), records.end(),
                                          [](const R& r) { return r.confidence.has_value(); });
  draw_panel(
      canvas, {0, h, w, h}, has_confidence ? "mean ST-CFM confidence" : "EPE (px)",
      {has_confidence ? series_of(records, "W", blue, [](const R& r) { return r.confidence; })
                      : series_of(records, "epe", blue, [](const R& r) { return r.epe; })},
      false, last);
  draw_panel(canvas, {w, h, w, h}, "throughput (pairs/s)",
             {series_of(records, "pairs/s", blue,
                        [](const R& r) { return std::optional(r.pairs_per_second); })},
             false, last);
  return canvas;
}

void write_training_plot(const std::string& path, const std::vector<StepRecord>& records) {
  write_png_atomic(path, plot_training_curves(records));
}

}  // namespace tistsl::stages
