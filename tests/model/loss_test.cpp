#include "model/loss.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tistsl::model {
namespace {

torch::Tensor pair(float a, float b) { return torch::tensor({a, b}).view({1, 1, 1, 2}); }

// init {0.5, 3}, iterations {2, 1} and {1, 1.5}, ground truth {1, 1}.
Prediction two_iteration_prediction() {
  Prediction prediction;
  prediction.init_disparity = pair(0.5f, 3.0f);
  prediction.iterations = {pair(2.0f, 1.0f), pair(1.0f, 1.5f)};
  return prediction;
}

const double kFirstWeight = std::pow(0.9, 15.0);  // two iterations: (0.9^(15/1))^1

TEST(IterationWeight, RunsFromNinePowerFifteenToOne) {
  EXPECT_NEAR(iteration_weight(0, 22), 0.2058911320946491, 1e-12);
  EXPECT_NEAR(iteration_weight(20, 22), std::pow(0.9, 15.0 / 21.0), 1e-12);
  EXPECT_DOUBLE_EQ(iteration_weight(21, 22), 1.0);
  EXPECT_DOUBLE_EQ(iteration_weight(0, 1), 1.0);
}

TEST(SequenceLoss, MatchesHandComputedValue) {
  // smooth-L1: (0.5 * 0.5^2 + (2 - 0.5)) / 2 = 0.8125; L1 means 0.5 and 0.25.
  const torch::Tensor gt = pair(1.0f, 1.0f);
  const torch::Tensor loss = sequence_loss(two_iteration_prediction(), gt, torch::ones_like(gt));
  EXPECT_NEAR(loss.item<double>(), 0.8125 + kFirstWeight * 0.5 + 0.25, 1e-6);
}

TEST(SequenceLoss, IgnoresInvalidAndOutOfRangePixels) {
  const torch::Tensor gt = pair(1.0f, 1.0f);
  const torch::Tensor loss = sequence_loss(two_iteration_prediction(), gt, pair(1.0f, 0.0f));
  EXPECT_NEAR(loss.item<double>(), 0.125 + kFirstWeight * 1.0 + 0.0, 1e-6);
  const torch::Tensor far = pair(1.0f, 500.0f);
  const torch::Tensor masked =
      sequence_loss(two_iteration_prediction(), far, torch::ones_like(far));
  EXPECT_NEAR(masked.item<double>(), 0.125 + kFirstWeight * 1.0 + 0.0, 1e-6);
}

TEST(SequenceLoss, WeightMapScalesEachPixel) {
  // sum(w * e) / 2 with w = {0.5, 1}: init (0.0625 + 1.5) / 2, iterations 0.5 / 2 and 0.5 / 2.
  const torch::Tensor gt = pair(1.0f, 1.0f);
  const torch::Tensor loss =
      sequence_loss(two_iteration_prediction(), gt, torch::ones_like(gt), {}, pair(0.5f, 1.0f));
  EXPECT_NEAR(loss.item<double>(), 0.78125 + kFirstWeight * 0.25 + 0.25, 1e-6);
}

TEST(SequenceLoss, NoValidPixelGivesZeroWithGradient) {
  Prediction prediction = two_iteration_prediction();
  prediction.iterations[1].set_requires_grad(true);
  const torch::Tensor gt = pair(1.0f, 1.0f);
  const torch::Tensor loss = sequence_loss(prediction, gt, torch::zeros_like(gt));
  EXPECT_EQ(loss.item<double>(), 0.0);
  EXPECT_TRUE(loss.requires_grad());
}

TEST(SequenceLoss, GradientReachesEveryIteration) {
  Prediction prediction = two_iteration_prediction();
  prediction.init_disparity.set_requires_grad(true);
  for (auto& iteration : prediction.iterations) iteration.set_requires_grad(true);
  const torch::Tensor gt = pair(1.0f, 1.0f);
  sequence_loss(prediction, gt, torch::ones_like(gt)).backward();
  // d/dpred0 = w0 * sign / 2; d/dinit of smooth-L1 = d / 2 for |d| < 1, sign / 2 beyond.
  EXPECT_NEAR(prediction.iterations[0].grad()[0][0][0][0].item<double>(), kFirstWeight / 2, 1e-6);
  EXPECT_NEAR(prediction.init_disparity.grad()[0][0][0][0].item<double>(), -0.25, 1e-6);
  EXPECT_NEAR(prediction.init_disparity.grad()[0][0][0][1].item<double>(), 0.5, 1e-6);
}

TEST(SequenceLoss, RejectsInferenceOutputsAndShapeMismatch) {
  Prediction inference;
  inference.iterations = {pair(1.0f, 1.0f)};
  const torch::Tensor gt = pair(1.0f, 1.0f);
  EXPECT_THROW(sequence_loss(inference, gt, torch::ones_like(gt)), c10::Error);
  const torch::Tensor wrong = torch::ones({1, 1, 2, 2});
  EXPECT_THROW(sequence_loss(two_iteration_prediction(), wrong, wrong), c10::Error);
}

}  // namespace
}  // namespace tistsl::model
