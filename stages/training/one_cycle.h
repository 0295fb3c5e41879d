// The one-cycle learning-rate schedule as IGEV-Stereo trains with it (PyTorch OneCycleLR with
// pct_start 0.01, cycle_momentum false, anneal_strategy 'linear', three_phase false): a linear
// warm-up from max_lr / div_factor to max_lr over the first pct_start of the steps, then a linear
// decay to max_lr / div_factor / final_div_factor at the last step.
//
// The schedule's only state is its step count, saved in checkpoints. Not thread-safe.
#pragma once

#include <cstdint>

namespace tistsl::stages {

struct OneCycleOptions {
  double max_lr = 2e-4;           // peak learning rate (paper and IGEV: 2e-4)
  int64_t total_steps = 100;      // length of the cycle, steps (IGEV: training steps + 100)
  double pct_start = 0.01;        // share of the cycle spent warming up
  double div_factor = 25.0;       // initial lr = max_lr / div_factor
  double final_div_factor = 1e4;  // final lr = initial lr / final_div_factor
};

class OneCycleSchedule {
 public:
  // Throws std::invalid_argument naming the option when max_lr <= 0, total_steps < 1, pct_start
  // outside (0, 1) or a divisor <= 0.
  explicit OneCycleSchedule(const OneCycleOptions& options);

  // The learning rate of the current step (step_count() steps taken).
  double lr() const { return lr_at(step_); }
  // The learning rate after `step` steps; throws std::out_of_range beyond total_steps, as
  // PyTorch does.
  double lr_at(int64_t step) const;
  void step() { ++step_; }

  int64_t step_count() const { return step_; }
  // Restores the state of a checkpoint; throws std::out_of_range outside [0, total_steps].
  void set_step_count(int64_t step);
  const OneCycleOptions& options() const { return options_; }

 private:
  OneCycleOptions options_;
  int64_t step_ = 0;
};

}  // namespace tistsl::stages
