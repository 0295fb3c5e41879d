#include "stages/training/training_rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace tistsl::stages {
namespace {

std::vector<double> draws(TrainingRng& rng, int n) {
  std::vector<double> values;
  for (int i = 0; i < n; ++i) {
    values.push_back(rng.uniform(-1.0, 1.0));
    values.push_back(static_cast<double>(rng.integer(3, 17)));
  }
  return values;
}

TEST(TrainingRng, StateRoundTripContinuesTheSameDraws) {
  TrainingRng rng(42);
  draws(rng, 5);
  const std::string state = rng.state();
  const std::vector<double> expected = draws(rng, 20);
  TrainingRng restored(7);
  restored.set_state(state);
  EXPECT_EQ(draws(restored, 20), expected);
}

TEST(TrainingRng, SameSeedSameDrawsOtherSeedOther) {
  TrainingRng a(1), b(1), c(2);
  const std::vector<double> first = draws(a, 10);
  EXPECT_EQ(first, draws(b, 10));
  EXPECT_NE(first, draws(c, 10));
}

TEST(TrainingRng, DrawsStayInTheirRanges) {
  TrainingRng rng(3);
  std::vector<int> seen(4, 0);
  for (int i = 0; i < 2000; ++i) {
    const double u = rng.uniform(2.0, 3.0);
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 3.0);
    const int64_t k = rng.integer(-2, 2);
    ASSERT_GE(k, -2);
    ASSERT_LT(k, 2);
    ++seen[static_cast<size_t>(k + 2)];
  }
  for (const int count : seen) EXPECT_GT(count, 400);  // about 500 each
  EXPECT_EQ(rng.uniform(5.0, 5.0), 5.0);
}

TEST(TrainingRng, PermutationHoldsEveryIndexOnce) {
  TrainingRng rng(4);
  std::vector<int> order = rng.permutation(9);
  std::sort(order.begin(), order.end());
  for (int i = 0; i < 9; ++i) EXPECT_EQ(order[static_cast<size_t>(i)], i);
}

TEST(TrainingRng, RejectsEmptyRangeAndBadState) {
  TrainingRng rng;
  EXPECT_THROW(rng.integer(3, 3), std::invalid_argument);
  EXPECT_THROW(rng.set_state("not a state"), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
