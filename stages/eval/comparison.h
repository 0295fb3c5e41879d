// Paired comparison of two methods evaluated on the same sequences (significance.h): for each of
// the six keys, a paired t-test and a Wilcoxon signed-rank test of method A against method B,
// either over frames (EPE and bad3 per frame, the TEPE keys per frame pair, pooled over all
// sequences, pairs kept only where both methods define the value) or over sequences (each
// sequence's value). Stateless and thread-safe.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "stages/eval/sequence_evaluator.h"
#include "stages/eval/significance.h"

namespace tistsl::stages {

enum class ComparisonUnit { kFrames, kSequences };

struct MetricComparison {
  std::string key;                           // as metric_keys()
  std::size_t pairs = 0;                     // paired values found
  double mean_a = kUndefined;                // mean of A's paired values
  double mean_b = kUndefined;                // mean of B's paired values
  std::optional<SignificanceTest> t_test;    // absent with fewer than 2 pairs
  std::optional<SignificanceTest> wilcoxon;  // absent when no difference is non-zero
};

struct MethodComparison {
  std::string name_a, name_b;
  ComparisonUnit unit = ComparisonUnit::kFrames;
  std::vector<MetricComparison> metrics;  // one per key, in metric_keys() order
};

// The paired values of `key` (0..5) in `a` and `b`, appended to *values_a and *values_b.
void paired_values(const EvaluationResult& a, const EvaluationResult& b, std::size_t key,
                   ComparisonUnit unit, std::vector<double>* values_a,
                   std::vector<double>* values_b);

// Throws std::invalid_argument when the two results do not hold the same sequences (names and
// frame counts, in order).
MethodComparison compare_methods(const EvaluationResult& a, const EvaluationResult& b,
                                 const std::string& name_a, const std::string& name_b,
                                 ComparisonUnit unit);

std::string unit_name(ComparisonUnit unit);  // "frames" | "sequences"

}  // namespace tistsl::stages
