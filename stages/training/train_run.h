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
// run_training opens the run and hands it, as TrainingSteps, to a step loop: by default the
// sequential one below (single-threaded apart from LibTorch's intra-op threads, set by the
// caller); pipeline/v2v_training_graph.h supplies a concurrent one for V2V.
#pragma once

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>

#include "stages/training/train_config.h"
#include "stages/training/trainer.h"

namespace tistsl::stages {

struct TrainSummary {
  int64_t first_step = 0;         // step the run started from (> 0 when resumed)
  int64_t last_step = 0;          // steps done when it ended
  double seconds = 0.0;           // wall time of the steps
  double pairs_per_second = 0.0;  // mean throughput of the steps run
  double final_loss = 0.0;
  std::string weights;  // exported weights.safetensors; empty when stopped early
};

// One step's batch as the run drew it, and the run's TrainingRng state right after that draw:
// what a checkpoint of that step stores, even when a loop has drawn later batches ahead.
struct DrawnBatch {
  TrainingBatch batch;
  std::string rng_state;
};

// An open run as a step loop drives it. A loop trains steps trainer().step_count() + 1 up to
// stop_step(): for each, draw() (in step order), the trainer's passes, update and EMA, then
// finish_step() (in step order, after that step's update_teacher and before the next
// student_update, since it may checkpoint the trainer). Not thread-safe: one call at a time.
class TrainingSteps {
 public:
  virtual ~TrainingSteps() = default;
  virtual const TrainConfig& config() const = 0;
  virtual Trainer& trainer() = 0;
  // The step count at which the loop ends: --stop-after, else --steps.
  virtual int64_t stop_step() const = 0;
  // Draws and augments the next step's batch from the run's generator (tensors on its device).
  virtual DrawnBatch draw() = 0;
  // Ends step trainer().step_count(): appends the log record, prints progress, and checkpoints
  // when due with `rng_state` (that step's DrawnBatch::rng_state). `seconds`: the step's wall
  // time.
  virtual void finish_step(const StepResult& result, double seconds,
                           const std::string& rng_state) = 0;
};

using StepLoop = std::function<void(TrainingSteps&)>;

// The sequential loop: draw, Trainer::step, finish_step, one step after the other.
void run_sequential_steps(TrainingSteps& steps);

// Runs the configuration with `loop` (default: run_sequential_steps), writing progress lines to
// `progress`. Throws std::invalid_argument for a bad configuration and std::runtime_error with
// one line naming the input and the rule otherwise (unreadable data, a run directory that holds
// a checkpoint without --resume, a checkpoint written under other settings, ...), or whatever
// the loop throws.
TrainSummary run_training(const TrainConfig& config, std::ostream& progress,
                          const StepLoop& loop = run_sequential_steps);

}  // namespace tistsl::stages
