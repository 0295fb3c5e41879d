#include "stages/matchers/st_cfm.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tistsl::stages {
namespace {

cv::Mat constant(float value) { return cv::Mat(4, 6, CV_32FC1, cv::Scalar(value)); }

float weight_at(const cv::Mat& forward, const cv::Mat& backward, StCfmOptions o = {}) {
  return st_cfm_confidence(forward, backward, o).at<float>(1, 2);
}

TEST(StCfm, FollowsThePaperFormula) {
  // W = 1 / (1 + exp(eps (|D_f - D_b| - tau))) with the paper's eps = 10, tau = 1.
  EXPECT_NEAR(weight_at(constant(10), constant(10)), 1.0 / (1.0 + std::exp(-10.0)), 1e-7);
  EXPECT_NEAR(weight_at(constant(10), constant(11)), 0.5, 1e-7);
  EXPECT_NEAR(weight_at(constant(10), constant(9.5f)), 1.0 / (1.0 + std::exp(-5.0)), 1e-6);
  EXPECT_NEAR(weight_at(constant(10), constant(8)), 1.0 / (1.0 + std::exp(10.0)), 1e-9);
}

TEST(StCfm, HugeDisagreementGivesZeroNotNan) {
  const cv::Mat w = st_cfm_confidence(constant(1), constant(500));
  EXPECT_EQ(w.at<float>(0, 0), 0.0f);
  EXPECT_EQ(cv::countNonZero(w != w), 0);  // no NaN
}

TEST(StCfm, TauAndEpsChangeTheTransition) {
  StCfmOptions o;
  o.tau = 2.0;
  EXPECT_NEAR(weight_at(constant(10), constant(12), o), 0.5, 1e-7);
  o = {};
  o.eps = 1.0;
  EXPECT_NEAR(weight_at(constant(10), constant(12), o), 1.0 / (1.0 + std::exp(1.0)), 1e-6);
}

TEST(StCfm, UnknownPixelsGetZeroWeight) {
  cv::Mat forward = constant(5), backward = constant(5);
  forward.at<float>(0, 0) = 0.0f;
  backward.at<float>(0, 1) = std::numeric_limits<float>::infinity();
  backward.at<float>(0, 2) = std::nanf("");
  const cv::Mat w = st_cfm_confidence(forward, backward);
  EXPECT_EQ(w.at<float>(0, 0), 0.0f);
  EXPECT_EQ(w.at<float>(0, 1), 0.0f);
  EXPECT_EQ(w.at<float>(0, 2), 0.0f);
  EXPECT_GT(w.at<float>(0, 3), 0.99f);
}

TEST(StCfm, ReadsItsOptionsByKey) {
  const StCfmOptions o = st_cfm_options_from({{"stcfm.eps", "5"}, {"stcfm.tau", "0.5"}});
  EXPECT_EQ(o.eps, 5.0);
  EXPECT_EQ(o.tau, 0.5);
  EXPECT_EQ(st_cfm_options_from({}).eps, 10.0);
}

TEST(StCfm, RejectsBadInputs) {
  EXPECT_THROW(st_cfm_confidence(constant(1), cv::Mat(3, 6, CV_32FC1)), std::invalid_argument);
  EXPECT_THROW(st_cfm_confidence(constant(1), cv::Mat(4, 6, CV_64FC1)), std::invalid_argument);
  EXPECT_THROW(st_cfm_confidence(cv::Mat(), cv::Mat()), std::invalid_argument);
  StCfmOptions o;
  o.eps = 0;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.tau = -1;
  EXPECT_THROW(validate(o), std::invalid_argument);
  EXPECT_THROW(st_cfm_options_from({{"stcfm.eps", "-3"}}), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
