// A whole `tistsl train` run: opens the data, builds or resumes the trainer, loops over steps
// with sampling and augmentation in the main thread, logs, checkpoints, and at the end exports
// the weights and plots the curves.
//
// Files in the run directory (config.out):
//   checkpoint.safetensors  the latest checkpoint (stages/training/checkpoint.h)
//   train_log.jsonl         one line per step (stages/training/training_log.h)
//   train.json              the configuration, data summary and architecture
//   student.safetensors     the student's weights, when the run reaches --steps
//   teacher.safetensors     the teacher's (i2v, v2v), likewise
//   weights.safetensors     the model to pass to predict / infer --weights: the teacher (i2v,
//                           v2v; the EMA model) or the student (pretrain), likewise
//   train_curves.png        the curves of the log (also when stopping early)
// Single-threaded apart from LibTorch's intra-op threads (set by the caller).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "stages/training/train_config.h"

namespace tistsl::stages {

struct TrainSummary {
  int64_t first_step = 0;         // step the run started from (> 0 when resumed)
  int64_t last_step = 0;          // steps done when it ended
  double seconds = 0.0;           // wall time of the steps
  double pairs_per_second = 0.0;  // mean throughput of the steps run
  double final_loss = 0.0;
  std::string weights;  // exported weights.safetensors; empty when stopped early
};

// Runs the configuration, writing progress lines to `progress`. Throws std::invalid_argument for
// a bad configuration and std::runtime_error with one line naming the input and the rule
// otherwise (unreadable data, a run directory that holds a checkpoint without --resume, a
// checkpoint written under other settings, ...).
TrainSummary run_training(const TrainConfig& config, std::ostream& progress);

}  // namespace tistsl::stages
