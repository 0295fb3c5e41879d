// Paired comparisons of two evaluation results over frames and over sequences.
#include "stages/eval/comparison.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tistsl::stages {
namespace {

SequenceMetrics sequence_with(const std::string& name, std::vector<double> epe,
                              std::vector<double> tepe) {
  SequenceMetrics s;
  s.name = name;
  s.frame_count = epe.size();
  for (const double e : epe) s.frames.push_back({e, 0.0, std::isnan(e) ? 0u : 10u});
  for (const double t : tepe) s.pairs.push_back({t, 0.0, t, 0.0, std::isnan(t) ? 0u : 10u});
  s.values.epe_px = mean_of_defined(epe);
  s.values.tepe_px = mean_of_defined(tepe);
  return s;
}

TEST(CompareMethods, PairsFramesWhereBothDefineTheValue) {
  const EvaluationResult a =
      summarize({sequence_with("s0", {1, 2, NAN}, {0.5, 0.7}), sequence_with("s1", {3, 4}, {0.2})},
                EvalProtocol::kCodd, false);
  const EvaluationResult b =
      summarize({sequence_with("s0", {2, 3, 5}, {0.6, NAN}), sequence_with("s1", {3.5, 6}, {0.4})},
                EvalProtocol::kCodd, false);
  std::vector<double> va, vb;
  paired_values(a, b, 0, ComparisonUnit::kFrames, &va, &vb);
  EXPECT_EQ(va, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(vb, (std::vector<double>{2, 3, 3.5, 6}));
  const MethodComparison frames = compare_methods(a, b, "A", "B", ComparisonUnit::kFrames);
  ASSERT_EQ(frames.metrics.size(), 6u);
  EXPECT_EQ(frames.metrics[0].key, "EPE_px");
  EXPECT_EQ(frames.metrics[0].pairs, 4u);
  EXPECT_DOUBLE_EQ(frames.metrics[0].mean_a, 2.5);
  ASSERT_TRUE(frames.metrics[0].t_test.has_value());
  EXPECT_LT(frames.metrics[0].t_test->statistic, 0.0);   // A is lower
  EXPECT_EQ(frames.metrics[2].pairs, 2u);                // TEPE: pair (s0, 1) undefined in B
  EXPECT_FALSE(frames.metrics[1].wilcoxon.has_value());  // bad3 identical: nothing to rank
  const MethodComparison sequences = compare_methods(a, b, "A", "B", ComparisonUnit::kSequences);
  EXPECT_EQ(sequences.metrics[0].pairs, 2u);
  EXPECT_EQ(sequences.metrics[1].pairs, 0u);  // bad3 undefined per sequence here
  EXPECT_FALSE(sequences.metrics[1].t_test.has_value());
}

TEST(CompareMethods, RejectsDifferentSequences) {
  const EvaluationResult a =
      summarize({sequence_with("s0", {1, 2}, {0.5})}, EvalProtocol::kCodd, false);
  const EvaluationResult b =
      summarize({sequence_with("s9", {1, 2}, {0.5})}, EvalProtocol::kCodd, false);
  EXPECT_THROW(compare_methods(a, b, "A", "B", ComparisonUnit::kFrames), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
