#include "stages/training/training_losses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace tistsl::stages {
namespace {

model::Prediction prediction_of(const torch::Tensor& init, const std::vector<torch::Tensor>& its) {
  model::Prediction p;
  p.init_disparity = init;
  p.iterations = its;
  return p;
}

TEST(StCfmWeight, MatchesTheFormula) {
  const torch::Tensor forward = torch::rand({2, 1, 8, 8}, torch::kFloat64) * 20;
  const torch::Tensor backward = torch::rand({2, 1, 8, 8}, torch::kFloat64) * 20;
  for (const auto& [eps, tau] : {std::pair{10.0, 1.0}, {5.0, 3.0}, {0.5, 0.0}}) {
    const torch::Tensor w = st_cfm_weight(forward, backward, eps, tau);
    const torch::Tensor expected =
        1.0 / (1.0 + torch::exp(eps * ((forward - backward).abs() - tau)));
    EXPECT_LT((w - expected).abs().max().item<double>(), 1e-12) << eps << " " << tau;
  }
}

TEST(StCfmWeight, LimitsAtTauAgreementAndLargeDisagreement) {
  const torch::Tensor zero = torch::zeros({5});
  // |diff| = tau gives exactly one half, whatever eps.
  const torch::Tensor at_tau = torch::tensor({1.0f, -1.0f, 2.5f, -2.5f, 0.0f});
  const torch::Tensor taus = torch::tensor({1.0f, 1.0f, 2.5f, 2.5f, 0.0f});
  for (int i = 0; i < 5; ++i) {
    EXPECT_FLOAT_EQ(st_cfm_weight(at_tau[i], zero[i], 10.0, taus[i].item<double>()).item<float>(),
                    0.5f);
  }
  // Agreement -> 1 as eps * tau grows; disagreement -> 0, with no overflow to NaN.
  EXPECT_GT(st_cfm_weight(zero, zero, 10.0, 1.0).min().item<float>(), 0.9999f);
  EXPECT_FLOAT_EQ(st_cfm_weight(zero, zero, 1000.0, 1.0).min().item<float>(), 1.0f);
  const torch::Tensor far = torch::full({5}, 1e4f);
  const torch::Tensor w = st_cfm_weight(far, zero, 10.0, 1.0);
  EXPECT_FALSE(torch::isnan(w).any().item<bool>());
  EXPECT_EQ(w.max().item<float>(), 0.0f);
  EXPECT_LT(st_cfm_weight(torch::full({1}, 3.0f), torch::zeros({1}), 10, 1).item<float>(), 3e-9f);
  // Monotonically decreasing in the disagreement.
  const torch::Tensor d = torch::linspace(0, 4, 41);
  const torch::Tensor ws = st_cfm_weight(d, torch::zeros_like(d), 10.0, 1.0);
  EXPECT_TRUE((ws.slice(0, 1) <= ws.slice(0, 0, -1)).all().item<bool>());
  EXPECT_THROW(st_cfm_weight(zero, zero, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(st_cfm_weight(zero, zero, 10.0, -1.0), std::invalid_argument);
}

TEST(ClipDistillationLoss, SumsTheFramesWeightedPerPixel) {
  const torch::Tensor target0 = torch::full({1, 1, 2, 2}, 4.0f);
  const torch::Tensor target1 = torch::full({1, 1, 2, 2}, 6.0f);
  // One iteration: loss = smooth_l1(init, t) + |pred - t|, as weighted means.
  const model::Prediction frame0 =
      prediction_of(torch::full({1, 1, 2, 2}, 4.0f), {torch::full({1, 1, 2, 2}, 5.0f)});
  const model::Prediction frame1 =
      prediction_of(torch::tensor({6.0f, 6.0f, 6.0f, 10.0f}).view({1, 1, 2, 2}),
                    {torch::tensor({6.0f, 6.0f, 8.0f, 6.0f}).view({1, 1, 2, 2})});
  const double unweighted =
      clip_distillation_loss({frame0, frame1}, {target0, target1}, {}).item<double>();
  // frame0: 0 + 1; frame1: smooth_l1 mean (0,0,0,3.5)/4 + |.| mean (0,0,2,0)/4.
  EXPECT_NEAR(unweighted, 1.0 + 3.5 / 4 + 2.0 / 4, 1e-6);
  const torch::Tensor w0 = torch::tensor({1.0f, 0.0f, 0.0f, 0.0f}).view({1, 1, 2, 2});
  const torch::Tensor w1 = torch::tensor({0.0f, 0.0f, 0.5f, 1.0f}).view({1, 1, 2, 2});
  const double weighted =
      clip_distillation_loss({frame0, frame1}, {target0, target1}, {w0, w1}).item<double>();
  EXPECT_NEAR(weighted, 1.0 / 4 + (3.5 * 1.0) / 4 + (2.0 * 0.5) / 4, 1e-6);
  const torch::Tensor ones = torch::ones({1, 1, 2, 2});
  EXPECT_NEAR(
      clip_distillation_loss({frame0, frame1}, {target0, target1}, {ones, ones}).item<double>(),
      unweighted, 1e-6);
  EXPECT_THROW(clip_distillation_loss({frame0}, {target0, target1}, {}), std::invalid_argument);
  EXPECT_THROW(clip_distillation_loss({frame0, frame1}, {target0, target1}, {w0}),
               std::invalid_argument);
  // `valid` leaves pixels out of the means: frame1 without its last pixel, (0,0,0)/3 + (0,0,2)/3.
  const torch::Tensor v1 = torch::tensor({1.0f, 1.0f, 1.0f, 0.0f}).view({1, 1, 2, 2});
  EXPECT_NEAR(clip_distillation_loss({frame0, frame1}, {target0, target1}, {}, {}, {ones, v1})
                  .item<double>(),
              1.0 + 2.0 / 3, 1e-6);
  EXPECT_THROW(clip_distillation_loss({frame0, frame1}, {target0, target1}, {}, {}, {ones}),
               std::invalid_argument);
}

TEST(ClipDistillationLoss, TargetsGetNoGradient) {
  const torch::Tensor target = torch::full({1, 1, 2, 2}, 3.0f).requires_grad_(true);
  const torch::Tensor pred = torch::zeros({1, 1, 2, 2}).requires_grad_(true);
  clip_distillation_loss({prediction_of(pred, {pred})}, {target}, {}).backward();
  EXPECT_FALSE(target.grad().defined());
  EXPECT_TRUE(pred.grad().defined());
}

TEST(MeanEndPointError, AveragesValidPixelsOnly) {
  const torch::Tensor gt = torch::tensor({1.0f, 2.0f, 3.0f, 500.0f});
  const torch::Tensor pred = torch::tensor({2.0f, 2.0f, 0.0f, 0.0f});
  const torch::Tensor valid = torch::tensor({1.0f, 1.0f, 0.0f, 1.0f});
  EXPECT_DOUBLE_EQ(mean_end_point_error(pred, gt, valid), 0.5);  // 500 >= max_disp is ignored
  EXPECT_DOUBLE_EQ(mean_end_point_error(pred, gt, torch::zeros({4})), 0.0);
}

}  // namespace
}  // namespace tistsl::stages
