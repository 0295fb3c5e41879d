// Paired significance tests between two methods scored on the same frames or sequences; two-sided
// p-values. The distributions come from Boost.Math (students_t, normal).
//
// - Paired t-test on d_i = a_i - b_i: t = mean(d) / (sd(d) / sqrt(n)), sd with n - 1, df = n - 1.
//   When every d_i is equal, t = 0 and p = 1 if they are 0, else t = +-inf and p = 0.
// - Wilcoxon signed-rank on the non-zero d_i (zeros dropped, Wilcoxon's method), |d_i| ranked with
//   average ranks for ties; the statistic is min(W+, W-). With n <= 50 non-zero differences, no
//   zero and no tie, the p-value comes from the exact null distribution of W+ (all 2^n sign
//   patterns, counted by dynamic programming): p = min(1, 2 min(P(W+ <= w), P(W+ >= w))).
//   Otherwise the normal approximation with mean n(n+1)/4, variance
//   n(n+1)(2n+1)/24 - sum(t^3 - t)/48 over tie groups of size t, and continuity correction:
//   z = (T - mean - 0.5 sign(T - mean)) / sd, p = 2 (1 - Phi(|z|)).
//   These match scipy.stats.wilcoxon(a, b) in 'exact' mode and in 'approx' mode with
//   correction=True (zero_method 'wilcox').
// Stateless and thread-safe.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace tistsl::stages {

struct SignificanceTest {
  std::string method;      // "paired t-test", "wilcoxon exact", "wilcoxon normal approximation"
  double statistic = 0.0;  // t, or min(W+, W-)
  double p_value = 1.0;    // two-sided
  std::size_t n = 0;       // pairs used (non-zero differences for Wilcoxon)
  double mean_difference = 0.0;  // mean of a - b over all pairs
};

// Throws std::invalid_argument when a and b differ in length, hold fewer than 2 pairs, or a value
// is not finite.
SignificanceTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b);

// Throws std::invalid_argument when a and b differ in length, a value is not finite, or no
// difference is non-zero.
SignificanceTest wilcoxon_signed_rank(const std::vector<double>& a, const std::vector<double>& b);

// The exact null distribution of W+ for n untied ranks 1..n: P(W+ = k), k = 0..n(n+1)/2.
// Throws std::invalid_argument for n > 1000.
std::vector<double> wilcoxon_null_distribution(std::size_t n);

}  // namespace tistsl::stages
