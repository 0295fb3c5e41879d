#include "stages/training/one_cycle.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace tistsl::stages {
namespace {

// PyTorch 1.13 OneCycleLR(max_lr 2e-4, total_steps 400, pct_start 0.01, cycle_momentum False,
// anneal_strategy 'linear'): the learning rate of optimizer step i.
TEST(OneCycleSchedule, MatchesPyTorchOneCycleLR) {
  const OneCycleSchedule schedule({2e-4, 400});
  const std::pair<int64_t, double> expected[] = {{0, 8e-06},
                                                 {1, 7.2e-05},
                                                 {2, 0.000136},
                                                 {3, 0.0002},
                                                 {4, 0.0001994949515151515},
                                                 {5, 0.00019898990303030304},
                                                 {100, 0.00015101029696969697},
                                                 {250, 7.525302424242426e-05},
                                                 {399, 8.000000000017542e-10},
                                                 {400, -5.042484848484952e-07}};
  for (const auto& [step, lr] : expected) {
    EXPECT_NEAR(schedule.lr_at(step), lr, 1e-15) << "step " << step;
  }
}

TEST(OneCycleSchedule, StepAdvancesAndRestores) {
  OneCycleSchedule schedule({1e-3, 1000});
  EXPECT_DOUBLE_EQ(schedule.lr(), 1e-3 / 25);
  schedule.step();
  schedule.step();
  EXPECT_EQ(schedule.step_count(), 2);
  EXPECT_DOUBLE_EQ(schedule.lr(), schedule.lr_at(2));
  OneCycleSchedule restored({1e-3, 1000});
  restored.set_step_count(2);
  EXPECT_DOUBLE_EQ(restored.lr(), schedule.lr());
  EXPECT_THROW(restored.set_step_count(1001), std::out_of_range);
  EXPECT_THROW(restored.lr_at(-1), std::out_of_range);
}

TEST(OneCycleSchedule, RejectsBadOptions) {
  EXPECT_THROW(OneCycleSchedule({0.0, 10}), std::invalid_argument);
  EXPECT_THROW(OneCycleSchedule({1e-3, 0}), std::invalid_argument);
  OneCycleOptions bad_pct{1e-3, 10};
  bad_pct.pct_start = 1.0;
  EXPECT_THROW(OneCycleSchedule{bad_pct}, std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
