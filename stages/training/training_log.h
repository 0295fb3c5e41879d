// The training log: one JSON object per step in RUNDIR/train_log.jsonl, appended and flushed as
// each step ends, and the end-of-run plot of its curves (OpenCV drawing).
//
// A line holds {"step", "loss", "image_loss", "video_loss", "keyframe_loss" (only with
// --keyframe-clips), "lr", "confidence", "epe",
// "grad_norm", "grad_norms" ({module group: norm}), "pairs_per_s", "seconds"}; "confidence" (mean
// ST-CFM weight, V2V) and "epe" (student on the labelled batch, px) are null when the stage has
// none. Not thread-safe.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace tistsl::stages {

struct StepRecord {
  int64_t step = 0;                          // steps completed, 1-based
  double loss = 0.0;                         // total student loss
  double image_loss = 0.0;                   // labelled-image term (pretrain, I2V), else 0
  double video_loss = 0.0;                   // clip term (I2V, V2V), else 0
  std::optional<double> keyframe_loss;       // keyframe-clip term (--keyframe-clips), else absent
  double lr = 0.0;                           // learning rate this step used
  std::optional<double> confidence;          // mean ST-CFM weight over the clip (V2V)
  std::optional<double> epe;                 // student's end-point error on the labelled pairs, px
  double grad_norm = 0.0;                    // gradient norm before clipping
  std::map<std::string, double> grad_norms;  // per module group (trainer.h), before clipping
  double pairs_per_second = 0.0;             // stereo pairs the student processed per second
  double seconds = 0.0;                      // wall time of the step, s
};

std::string to_json_line(const StepRecord& record);
// Throws std::runtime_error naming `source` when the line is not a record.
StepRecord parse_json_line(const std::string& line, const std::string& source);

// Every record of a log; empty when the file is absent. A torn last line (a process killed while
// writing it) is dropped; a malformed line elsewhere throws std::runtime_error naming the file
// and the line number.
std::vector<StepRecord> read_training_log(const std::string& path);

class TrainingLog {
 public:
  // Keeps the records of `path` with step <= keep_until (0 = none: a new log), rewriting the
  // file atomically, and opens it for appending. Throws std::runtime_error naming the file.
  TrainingLog(const std::string& path, int64_t keep_until);

  // Writes one line and flushes it.
  void append(const StepRecord& record);
  const std::vector<StepRecord>& records() const { return records_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::vector<StepRecord> records_;
};

// A 2 x 2 panel picture of the curves against the step: loss (log scale, total and terms),
// learning rate, ST-CFM confidence or EPE, throughput. CV_8UC3; a blank note when empty.
cv::Mat plot_training_curves(const std::vector<StepRecord>& records, cv::Size size = {1000, 700});

// plot_training_curves written as PNG atomically.
void write_training_plot(const std::string& path, const std::vector<StepRecord>& records);

}  // namespace tistsl::stages
