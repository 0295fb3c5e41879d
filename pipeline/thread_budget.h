// The process-wide thread budget shared by oneTBB graphs and LibTorch's intra-op pool.
#pragma once

#include <tbb/global_control.h>

#include <memory>

namespace tistsl::pipeline {

// Sets LibTorch's intra-op threads (its default here is 1) and caps oneTBB's parallelism to the
// same number while alive, so graph nodes and tensor kernels never oversubscribe the cores.
// Create one in main, before any work; not thread-safe.
class ThreadBudget {
 public:
  // threads >= 1, or 0 for every hardware thread; throws std::invalid_argument otherwise.
  explicit ThreadBudget(int threads);
  ~ThreadBudget();
  ThreadBudget(const ThreadBudget&) = delete;
  ThreadBudget& operator=(const ThreadBudget&) = delete;

  int threads() const { return threads_; }

 private:
  int threads_;
  std::unique_ptr<tbb::global_control> control_;
};

}  // namespace tistsl::pipeline
