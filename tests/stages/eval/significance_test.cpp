// Paired tests against scipy.stats 1.10.1 (Debian's python3-scipy), values computed once with
// /usr/bin/python3 and hard-coded here:
//   stats.ttest_rel(a, b); stats.wilcoxon(a, b, mode='exact');
//   stats.wilcoxon(a, b, mode='approx', correction=True)  (zero_method 'wilcox')
#include "stages/eval/significance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tistsl::stages {
namespace {

// Student's (1908) sleep data, Cushny and Peebles: extra hours of sleep under two drugs.
const std::vector<double> kSleepDrug1 = {0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0};
const std::vector<double> kSleepDrug2 = {1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4};

TEST(PairedTTest, MatchesScipyOnStudentsSleepData) {
  const SignificanceTest test = paired_t_test(kSleepDrug1, kSleepDrug2);
  // The textbook value t = -4.062 with 9 degrees of freedom.
  EXPECT_NEAR(test.statistic, -4.062127683382037, 1e-12);
  EXPECT_NEAR(test.p_value, 0.00283289019738427, 1e-12);
  EXPECT_EQ(test.n, 10u);
  EXPECT_NEAR(test.mean_difference, -1.58, 1e-12);
}

TEST(PairedTTest, MatchesScipyOnTwentyPairs) {
  const std::vector<double> a = {2.0409,  -2.5557, 0.4181, -0.5678, -0.4526, -0.2156, -2.02,
                                 -0.2319, -0.8652, 3.323,  0.2258,  -0.3526, -0.2813, -0.668,
                                 -1.0552, -0.3908, 0.4819, -0.2386, 0.9578,  -0.1998};
  const std::vector<double> b = {2.4652,  -0.6098, 1.3632,  -0.673,  -0.2355, 0.7249, 0.3151,
                                 -0.1016, -0.7088, 4.7253,  -0.2607, -0.2444, 1.0013, 0.3123,
                                 -0.5636, 0.6793,  -1.9462, 1.1828,  0.3981,  -1.4684};
  const SignificanceTest t = paired_t_test(a, b);
  EXPECT_NEAR(t.statistic, -1.818308042469024, 1e-12);
  EXPECT_NEAR(t.p_value, 0.08481848434026024, 1e-12);
  const SignificanceTest w = wilcoxon_signed_rank(a, b);  // n = 20, no tie: exact
  EXPECT_EQ(w.method, "wilcoxon exact");
  EXPECT_DOUBLE_EQ(w.statistic, 51.0);
  EXPECT_NEAR(w.p_value, 0.04405403137207031, 1e-14);
}

TEST(PairedTTest, ConstantDifferencesAndBadInputs) {
  EXPECT_EQ(paired_t_test({1, 2, 3}, {1, 2, 3}).p_value, 1.0);
  const SignificanceTest shifted = paired_t_test({2, 3, 4}, {1, 2, 3});
  EXPECT_EQ(shifted.p_value, 0.0);
  EXPECT_TRUE(std::isinf(shifted.statistic));
  EXPECT_THROW(paired_t_test({1}, {2}), std::invalid_argument);
  EXPECT_THROW(paired_t_test({1, 2}, {2}), std::invalid_argument);
  EXPECT_THROW(paired_t_test({1, NAN}, {2, 3}), std::invalid_argument);
}

TEST(WilcoxonSignedRank, ExactDistributionWithoutTies) {
  // Hollander and Wolfe's depression scores, the example of R's wilcox.test: V = W+ = 40,
  // p = 0.03906.
  const std::vector<double> x = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  const SignificanceTest test = wilcoxon_signed_rank(x, y);
  EXPECT_EQ(test.method, "wilcoxon exact");
  EXPECT_DOUBLE_EQ(test.statistic, 5.0);
  EXPECT_NEAR(test.p_value, 0.0390625, 1e-15);  // 20 / 512: an exact table value
}

TEST(WilcoxonSignedRank, NormalApproximationWithTiesZerosAndContinuity) {
  // Wikipedia's signed-rank example with two pairs added, so that it holds a zero and ties.
  const std::vector<double> x = {125, 115, 130, 140, 140, 115, 140, 125, 140, 135, 121, 112};
  const std::vector<double> y = {110, 122, 125, 120, 140, 124, 123, 137, 135, 145, 120, 111};
  const SignificanceTest test = wilcoxon_signed_rank(x, y);  // one zero, two tie groups
  EXPECT_EQ(test.method, "wilcoxon normal approximation");
  EXPECT_EQ(test.n, 11u);
  EXPECT_DOUBLE_EQ(test.statistic, 26.0);
  EXPECT_NEAR(test.p_value, 0.5629317220458527, 1e-12);
}

TEST(WilcoxonSignedRank, NormalApproximationAboveFiftyPairs) {
  std::vector<double> a, b;
  for (int i = 0; i < 60; ++i) {
    a.push_back(std::sin(i) * 3);
    b.push_back(std::cos(0.7 * i) + 0.3);
  }
  const SignificanceTest test = wilcoxon_signed_rank(a, b);
  EXPECT_EQ(test.method, "wilcoxon normal approximation");
  EXPECT_DOUBLE_EQ(test.statistic, 823.0);
  EXPECT_NEAR(test.p_value, 0.5005741272636083, 1e-12);
  EXPECT_NEAR(paired_t_test(a, b).p_value, 0.5043248062641656, 1e-12);
}

TEST(WilcoxonSignedRank, NullDistributionCountsSignPatterns) {
  // n = 5: the number of subsets of {1..5} with each sum, over 2^5.
  const std::vector<double> expected = {1, 1, 1, 2, 2, 3, 3, 3, 3, 3, 3, 2, 2, 1, 1, 1};
  const std::vector<double> pmf = wilcoxon_null_distribution(5);
  ASSERT_EQ(pmf.size(), expected.size());
  for (std::size_t k = 0; k < pmf.size(); ++k) EXPECT_DOUBLE_EQ(pmf[k] * 32, expected[k]) << k;
  EXPECT_THROW(wilcoxon_null_distribution(1001), std::invalid_argument);
}

TEST(WilcoxonSignedRank, RejectsAllZeroDifferences) {
  EXPECT_THROW(wilcoxon_signed_rank({1, 2}, {1, 2}), std::invalid_argument);
  EXPECT_THROW(wilcoxon_signed_rank({1, 2}, {1}), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
