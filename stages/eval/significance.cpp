#include "stages/eval/significance.h"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace tistsl::stages {

namespace {

constexpr std::size_t kMaxExactWilcoxon = 50;

std::vector<double> differences(const std::vector<double>& a, const std::vector<double>& b,
                                const std::string& test) {
  if (a.size() != b.size()) {
    throw std::invalid_argument(test + ": the two samples must pair up, got " +
                                std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                                " values");
  }
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) {
      throw std::invalid_argument(test + ": pair " + std::to_string(i) + " is not finite");
    }
    d[i] = a[i] - b[i];
  }
  return d;
}

double mean(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

// Average ranks (1-based) of `values`, and the sizes of the tie groups.
std::vector<double> average_ranks(const std::vector<double>& values,
                                  std::vector<std::size_t>* tie_sizes) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t i, std::size_t j) { return values[i] < values[j]; });
  std::vector<double> ranks(values.size());
  for (std::size_t start = 0; start < order.size();) {
    std::size_t end = start + 1;
    while (end < order.size() && values[order[end]] == values[order[start]]) ++end;
    const double rank = 0.5 * static_cast<double>(start + 1 + end);  // mean of start+1 .. end
    for (std::size_t k = start; k < end; ++k) ranks[order[k]] = rank;
    if (end - start > 1) tie_sizes->push_back(end - start);
    start = end;
  }
  return ranks;
}

double wilcoxon_exact_p(std::size_t n, double w_plus) {
  const std::vector<double> pmf = wilcoxon_null_distribution(n);
  const auto w = static_cast<std::size_t>(std::llround(w_plus));  // no ties: an integer
  double at_most = 0.0, at_least = 0.0;
  for (std::size_t k = 0; k < pmf.size(); ++k) {
    if (k <= w) at_most += pmf[k];
    if (k >= w) at_least += pmf[k];
  }
  return std::min(1.0, 2.0 * std::min(at_most, at_least));
}

double wilcoxon_normal_p(std::size_t n, double statistic,
                         const std::vector<std::size_t>& tie_sizes) {
  const double count = static_cast<double>(n);
  const double expected = count * (count + 1.0) / 4.0;
  double variance = count * (count + 1.0) * (2.0 * count + 1.0) / 24.0;
  for (const std::size_t t : tie_sizes) {
    const double size = static_cast<double>(t);
    variance -= (size * size * size - size) / 48.0;
  }
  if (variance <= 0.0) return 1.0;  // every |d| tied in one group of one: nothing to test
  const double offset = statistic - expected;
  const double correction = offset > 0 ? 0.5 : (offset < 0 ? -0.5 : 0.0);
  const double z = (offset - correction) / std::sqrt(variance);
  const boost::math::normal standard_normal;
  return std::min(1.0,
                  2.0 * boost::math::cdf(boost::math::complement(standard_normal, std::abs(z))));
}

}  // namespace

SignificanceTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  const std::vector<double> d = differences(a, b, "paired t-test");
  if (d.size() < 2) {
    throw std::invalid_argument("paired t-test needs at least 2 pairs, got " +
                                std::to_string(d.size()));
  }
  SignificanceTest test;
  test.method = "paired t-test";
  test.n = d.size();
  test.mean_difference = mean(d);
  double squares = 0.0;
  for (const double value : d)
    squares += (value - test.mean_difference) * (value - test.mean_difference);
  const double n = static_cast<double>(d.size());
  const double standard_error = std::sqrt(squares / (n - 1.0)) / std::sqrt(n);
  if (standard_error == 0.0) {
    const bool none = test.mean_difference == 0.0;
    test.statistic =
        none ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), test.mean_difference);
    test.p_value = none ? 1.0 : 0.0;
    return test;
  }
  test.statistic = test.mean_difference / standard_error;
  const boost::math::students_t distribution(n - 1.0);
  test.p_value = std::min(
      1.0, 2.0 * boost::math::cdf(boost::math::complement(distribution, std::abs(test.statistic))));
  return test;
}

SignificanceTest wilcoxon_signed_rank(const std::vector<double>& a, const std::vector<double>& b) {
  const std::vector<double> all = differences(a, b, "wilcoxon signed-rank test");
  std::vector<double> d, magnitudes;
  for (const double value : all) {
    if (value == 0.0) continue;
    d.push_back(value);
    magnitudes.push_back(std::abs(value));
  }
  if (d.empty()) {
    throw std::invalid_argument("wilcoxon signed-rank test: every difference is zero");
  }
  std::vector<std::size_t> tie_sizes;
  const std::vector<double> ranks = average_ranks(magnitudes, &tie_sizes);
  double w_plus = 0.0, w_minus = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) (d[i] > 0 ? w_plus : w_minus) += ranks[i];
  SignificanceTest test;
  test.n = d.size();
  test.mean_difference = mean(all);
  test.statistic = std::min(w_plus, w_minus);
  const bool exact = d.size() <= kMaxExactWilcoxon && tie_sizes.empty() && d.size() == all.size();
  test.method = exact ? "wilcoxon exact" : "wilcoxon normal approximation";
  test.p_value = exact ? wilcoxon_exact_p(d.size(), w_plus)
                       : wilcoxon_normal_p(d.size(), test.statistic, tie_sizes);
  return test;
}

std::vector<double> wilcoxon_null_distribution(std::size_t n) {
  if (n > 1000) {
    throw std::invalid_argument("wilcoxon null distribution: n must be <= 1000, got " +
                                std::to_string(n));
  }
  // P_n(k) = (P_{n-1}(k) + P_{n-1}(k - n)) / 2: rank n is either positive or negative.
  std::vector<double> pmf(n * (n + 1) / 2 + 1, 0.0);
  pmf[0] = 1.0;
  for (std::size_t rank = 1; rank <= n; ++rank) {
    const std::size_t top = rank * (rank + 1) / 2;
    for (std::size_t k = top + 1; k-- > 0;) {
      pmf[k] = 0.5 * (pmf[k] + (k >= rank ? pmf[k - rank] : 0.0));
    }
  }
  return pmf;
}

}  // namespace tistsl::stages
