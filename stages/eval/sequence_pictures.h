// Collects, frame by frame, what a report shows of one sequence, keeping only small pieces (the
// profile slice of each frame and a few error maps) so that long sequences need little memory:
// - temporal profiles (pictures.h) of the left video, of the ground truth and of each method's
//   disparity, all colourised with one fixed range per sequence: disparity_range of the ground
//   truth slices pooled over time (or of the first method's slices when there is no ground truth);
// - error maps of every method at up to `error_map_frames` frames spread over the sequence;
// - per-frame EPE and per-pair TEPE curves of every method, from their SequenceMetrics.
// Not thread-safe: one collector per sequence.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stages/eval/pictures.h"
#include "stages/eval/report.h"
#include "stages/eval/sequence_evaluator.h"

namespace tistsl::stages {

struct SequencePictureOptions {
  ProfileLine line;              // the image row (or column) sliced; default the middle row
  int error_map_frames = 3;      // error maps per method, frames spread evenly
  float max_error_px = 5.0f;     // error maps saturate here, px
  int min_profile_steps = 120;   // time steps are repeated until the time axis is this long, px
  float min_disparity = 1.0f;    // ground truth known when min < g < max (CODD), px
  float max_disparity = 210.0f;  // px
};

class SequencePictures {
 public:
  // `methods` names the predictions passed to add_frame, in order; `frame_count` is the length of
  // the sequence (to spread the error maps). Throws std::invalid_argument for no method or
  // frame_count 0.
  SequencePictures(std::string sequence, std::vector<std::string> methods, std::size_t frame_count,
                   SequencePictureOptions options = {});

  // The next frame: the left image (CV_8UC3, may be empty), one CV_32FC1 prediction per method
  // and the ground truth (CV_32FC1, may be empty), all of one size. Throws std::invalid_argument
  // for a wrong count, type or size, or a profile line outside the image.
  void add_frame(const cv::Mat& left, const std::vector<cv::Mat>& predictions,
                 const cv::Mat& ground_truth);

  // The report section; `metrics` (optional, one per method) add the TEPE/EPE curves. Throws
  // std::logic_error when no frame was added.
  ReportSection section(const std::vector<const SequenceMetrics*>& metrics = {}) const;

 private:
  std::vector<ReportImage> curve_images(const std::vector<const SequenceMetrics*>& metrics) const;

  std::string sequence_;
  std::vector<std::string> methods_;
  std::size_t frame_count_;
  SequencePictureOptions options_;
  std::size_t added_ = 0;
  cv::Mat first_left_;
  std::vector<cv::Mat> left_slices_, truth_slices_;
  std::vector<std::vector<cv::Mat>> method_slices_;  // [method][frame]
  std::vector<ReportImage> error_maps_;
};

}  // namespace tistsl::stages
