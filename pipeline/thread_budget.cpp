#include "pipeline/thread_budget.h"

#include <torch/torch.h>

#include <stdexcept>
#include <string>
#include <thread>

namespace tistsl::pipeline {

ThreadBudget::ThreadBudget(int threads) {
  if (threads < 0) {
    throw std::invalid_argument("--threads must be >= 0 (0 = all cores), got " +
                                std::to_string(threads));
  }
  threads_ =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads_);
  control_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                   static_cast<size_t>(threads_));
}

ThreadBudget::~ThreadBudget() = default;

}  // namespace tistsl::pipeline
