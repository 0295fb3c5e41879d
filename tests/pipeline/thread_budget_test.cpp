#include "pipeline/thread_budget.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <torch/torch.h>

namespace tistsl::pipeline {
namespace {

TEST(ThreadBudget, SetsTorchAndTbbToTheSameCount) {
  {
    ThreadBudget budget(1);
    EXPECT_EQ(budget.threads(), 1);
    EXPECT_EQ(torch::get_num_threads(), 1);
    EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), 1u);
  }
  ThreadBudget all(0);
  EXPECT_GE(all.threads(), 1);
  EXPECT_EQ(torch::get_num_threads(), all.threads());
}

TEST(ThreadBudget, RejectsNegativeCounts) { EXPECT_THROW(ThreadBudget(-1), std::invalid_argument); }

}  // namespace
}  // namespace tistsl::pipeline
