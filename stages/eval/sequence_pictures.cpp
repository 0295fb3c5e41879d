#include "stages/eval/sequence_pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <utility>

#include "stages/eval/disparity_metrics.h"
#include "stages/io/disparity_color.h"

namespace tistsl::stages {

namespace {

std::string format_px(float value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", value);
  return text;
}

// The 1-pixel slice of `frame` the line selects, copied.
cv::Mat slice_of(const cv::Mat& frame, const ProfileLine& line) {
  const int index = resolve_profile_index(line, frame.size());
  return (line.axis == ProfileAxis::kRow ? frame.row(index) : frame.col(index)).clone();
}

// Slices stacked over time: slice t is a 1-pixel line, so temporal_profile on line 0 stacks them.
cv::Mat stack(const std::vector<cv::Mat>& slices, ProfileAxis axis, int repeat) {
  return temporal_profile(slices, ProfileLine{axis, 0}, repeat);
}

std::set<std::size_t> spread_frames(std::size_t frame_count, int wanted) {
  std::set<std::size_t> frames;
  if (wanted <= 0) return frames;
  if (wanted == 1) return {frame_count / 2};
  for (int i = 0; i < wanted; ++i) {
    frames.insert(static_cast<std::size_t>(
        std::lround(static_cast<double>(i) * static_cast<double>(frame_count - 1) / (wanted - 1))));
  }
  return frames;
}

}  // namespace

SequencePictures::SequencePictures(std::string sequence, std::vector<std::string> methods,
                                   std::size_t frame_count, SequencePictureOptions options)
    : sequence_(std::move(sequence)),
      methods_(std::move(methods)),
      frame_count_(frame_count),
      options_(options),
      method_slices_(methods_.size()) {
  if (methods_.empty()) throw std::invalid_argument("sequence pictures: no method");
  if (frame_count_ == 0) throw std::invalid_argument("sequence pictures: frame count is 0");
}

void SequencePictures::add_frame(const cv::Mat& left, const std::vector<cv::Mat>& predictions,
                                 const cv::Mat& ground_truth) {
  if (predictions.size() != methods_.size()) {
    throw std::invalid_argument("sequence pictures: " + std::to_string(predictions.size()) +
                                " predictions for " + std::to_string(methods_.size()) + " methods");
  }
  const cv::Size size = predictions.front().size();
  for (const cv::Mat& prediction : predictions) require_disparity_map(prediction, "prediction");
  for (const cv::Mat& m : {left, ground_truth}) {
    for (const cv::Mat& p : predictions) {
      if ((!m.empty() && m.size() != size) || p.size() != size) {
        throw std::invalid_argument("sequence pictures: the maps of frame " +
                                    std::to_string(added_) + " differ in size");
      }
    }
  }
  if (!left.empty()) {
    if (left.type() != CV_8UC3) throw std::invalid_argument("sequence pictures: left not CV_8UC3");
    if (first_left_.empty()) first_left_ = left.clone();
    left_slices_.push_back(slice_of(left, options_.line));
  }
  if (!ground_truth.empty()) {
    // Unknown ground truth (outside the validity range) is drawn black and kept out of the range.
    cv::Mat slice = slice_of(ground_truth, options_.line);
    slice.setTo(0.0f, ~((slice > options_.min_disparity) & (slice < options_.max_disparity)));
    truth_slices_.push_back(slice);
  }
  for (std::size_t m = 0; m < methods_.size(); ++m) {
    method_slices_[m].push_back(slice_of(predictions[m], options_.line));
  }
  if (!ground_truth.empty() &&
      spread_frames(frame_count_, options_.error_map_frames).count(added_) > 0) {
    for (std::size_t m = 0; m < methods_.size(); ++m) {
      error_maps_.push_back({methods_[m] + ", frame " + std::to_string(added_) + ": |d - g|, 0.." +
                                 format_px(options_.max_error_px) +
                                 " px (Jet), black = no ground truth",
                             error_map(predictions[m], ground_truth, options_.max_error_px,
                                       options_.min_disparity, options_.max_disparity)});
    }
  }
  ++added_;
}

ReportSection SequencePictures::section(const std::vector<const SequenceMetrics*>& metrics) const {
  if (added_ == 0) throw std::logic_error("sequence pictures: no frame added");
  const ProfileAxis axis = options_.line.axis;
  const bool rows = axis == ProfileAxis::kRow;
  const int repeat = std::max(
      1, (options_.min_profile_steps + static_cast<int>(added_) - 1) / static_cast<int>(added_));
  // One colour range for every disparity profile of the sequence.
  const std::vector<cv::Mat>& range_source =
      truth_slices_.empty() ? method_slices_.front() : truth_slices_;
  const auto [low, high] = disparity_range(stack(range_source, axis, 1));
  ReportSection section;
  section.title = "Sequence " + sequence_;
  section.note = std::string("Temporal profiles: the image ") + (rows ? "row" : "column") +
                 " marked in green, stacked over time (" + (rows ? "down" : "to the right") + ", " +
                 std::to_string(added_) + " frames); disparity in Jet over " + format_px(low) +
                 ".." + format_px(high) + " px.";
  if (!first_left_.empty()) {
    section.images.push_back(
        {"left frame 0, slice in green", mark_profile_line(first_left_, options_.line)});
    section.images.push_back({"left video profile", stack(left_slices_, axis, repeat)});
  }
  if (!truth_slices_.empty()) {
    section.images.push_back({"ground truth profile",
                              colorize_disparity(stack(truth_slices_, axis, repeat), low, high)});
  }
  for (std::size_t m = 0; m < methods_.size(); ++m) {
    section.images.push_back(
        {methods_[m] + " profile",
         colorize_disparity(stack(method_slices_[m], axis, repeat), low, high)});
  }
  section.images.insert(section.images.end(), error_maps_.begin(), error_maps_.end());
  for (ReportImage& curve : curve_images(metrics)) section.images.push_back(std::move(curve));
  return section;
}

std::vector<ReportImage> SequencePictures::curve_images(
    const std::vector<const SequenceMetrics*>& metrics) const {
  std::vector<PlotSeries> tepe, epe;
  bool any_tepe = false, any_epe = false;
  for (std::size_t m = 0; m < metrics.size() && m < methods_.size(); ++m) {
    if (metrics[m] == nullptr) continue;
    PlotSeries t{methods_[m], {}, series_color(m)};
    PlotSeries e{methods_[m], {}, series_color(m)};
    for (const PairErrors& pair : metrics[m]->pairs) {
      t.y.push_back(pair.pixels ? pair.tepe_px : kUndefined);
      any_tepe = any_tepe || pair.pixels > 0;
    }
    for (const FrameErrors& frame : metrics[m]->frames) {
      e.y.push_back(frame.pixels ? frame.epe_px : kUndefined);
      any_epe = any_epe || frame.pixels > 0;
    }
    tepe.push_back(std::move(t));
    epe.push_back(std::move(e));
  }
  std::vector<ReportImage> images;
  if (any_tepe) {
    const std::string title = "TEPE per frame pair (t-1, t)";
    images.push_back({title, line_plot(tepe, {title, "frame t", "px", {640, 320}, 1.0})});
  }
  if (any_epe) {
    const std::string title = "EPE per frame";
    images.push_back({title, line_plot(epe, {title, "frame", "px", {640, 320}, 0.0})});
  }
  return images;
}

}  // namespace tistsl::stages
