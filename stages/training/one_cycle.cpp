#include "stages/training/one_cycle.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

namespace {

double linear(double start, double end, double fraction) {
  return start + (end - start) * fraction;
}

}  // namespace

OneCycleSchedule::OneCycleSchedule(const OneCycleOptions& options) : options_(options) {
  if (!(options.max_lr > 0) || !std::isfinite(options.max_lr)) {
    throw std::invalid_argument("one-cycle max_lr must be finite and > 0, got " +
                                std::to_string(options.max_lr));
  }
  if (options.total_steps < 1) {
    throw std::invalid_argument("one-cycle total_steps must be >= 1, got " +
                                std::to_string(options.total_steps));
  }
  if (!(options.pct_start > 0 && options.pct_start < 1)) {
    throw std::invalid_argument("one-cycle pct_start must be in (0, 1), got " +
                                std::to_string(options.pct_start));
  }
  if (!(options.div_factor > 0 && options.final_div_factor > 0)) {
    throw std::invalid_argument("one-cycle div_factor and final_div_factor must be > 0");
  }
}

double OneCycleSchedule::lr_at(int64_t step) const {
  if (step < 0 || step > options_.total_steps) {
    throw std::out_of_range("one-cycle schedule: step " + std::to_string(step) +
                            " is outside [0, " + std::to_string(options_.total_steps) + "]");
  }
  const double initial = options_.max_lr / options_.div_factor;
  const double final_lr = initial / options_.final_div_factor;
  // PyTorch's phase boundaries: the warm-up ends at pct_start * total - 1, the decay at total - 1.
  const double warm_end = options_.pct_start * static_cast<double>(options_.total_steps) - 1.0;
  const double decay_end = static_cast<double>(options_.total_steps) - 1.0;
  const double s = static_cast<double>(step);
  if (s <= warm_end) return linear(initial, options_.max_lr, warm_end > 0 ? s / warm_end : 1.0);
  const double span = decay_end - warm_end;
  return linear(options_.max_lr, final_lr, span > 0 ? (s - warm_end) / span : 1.0);
}

void OneCycleSchedule::set_step_count(int64_t step) {
  lr_at(step);  // validates
  step_ = step;
}

}  // namespace tistsl::stages
