// Parity with the official IGEV-Stereo code: the fixtures in ../shared/fixtures/igev_parity were
// produced by running it (float32, CPU) with the weights in weights.safetensors.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>

#include "model/loss.h"
#include "model/safetensors.h"
#include "model/tis_stereo.h"
#include "model/weights.h"
#include "tests/test_paths.h"

namespace tistsl::model {
namespace {

constexpr double kTolerance = 1e-3;

using Case = std::map<std::string, torch::Tensor>;

// max |actual - expected| within tolerance * max |expected| (features, gradients).
void expect_relative(const torch::Tensor& actual, const Case& expected, const std::string& key) {
  ASSERT_TRUE(expected.count(key)) << "fixture lacks " << key;
  const torch::Tensor& reference = expected.at(key);
  ASSERT_TRUE(actual.defined()) << key << " was not computed";
  ASSERT_EQ(actual.sizes(), reference.sizes()) << key;
  const double scale = reference.abs().max().item<double>();
  const double error = (actual.detach() - reference).abs().max().item<double>();
  EXPECT_LE(error, kTolerance * std::max(scale, 1e-12))
      << key << ": max |diff| " << error << ", max |reference| " << scale;
}

// max |actual - expected| within tolerance pixels (disparities).
void expect_absolute(const torch::Tensor& actual, const Case& expected, const std::string& key) {
  ASSERT_TRUE(expected.count(key)) << "fixture lacks " << key;
  const torch::Tensor& reference = expected.at(key);
  ASSERT_TRUE(actual.defined()) << key << " was not computed";
  ASSERT_EQ(actual.sizes(), reference.sizes()) << key;
  const double error = (actual.detach() - reference).abs().max().item<double>();
  EXPECT_LE(error, kTolerance) << key << ": max |diff| " << error << " px";
}

class Parity : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const auto shared = tistsl::testing::shared_dir();
    if (!shared) GTEST_SKIP() << "../shared is absent: parity fixtures skipped";
    const std::string dir = *shared + "/fixtures/igev_parity/";
    fixture_ = read_safetensors(dir + GetParam() + ".safetensors").tensors;
    network_ = TisStereo(TisOptions::official());
    const LoadReport report = load_weights(*network_, dir + "weights.safetensors");
    ASSERT_TRUE(report.official_checkpoint) << report.summary;
    if (GetParam() == "teddy_128x256") replay_cones_training_forward(dir);
  }

  // The fixtures come from one official model instance that ran the cones case, training step
  // included, before the teddy case. A train-mode forward updates the BatchNorm3d running
  // statistics (momentum 0.1), so teddy's eval-mode outputs were computed with those updated
  // statistics; replaying that forward here reproduces them bit for bit (and checks that our
  // BatchNorm3d updates its statistics exactly as PyTorch does). Train-mode outputs do not
  // depend on running statistics.
  void replay_cones_training_forward(const std::string& dir) {
    const Case cones = read_safetensors(dir + "cones_64x128.safetensors").tensors;
    network_->train();
    network_->freeze_batchnorm2d();
    network_->forward(cones.at("input.left"), cones.at("input.right"), 3, Outputs::kTraining);
  }

  const torch::Tensor& left() const { return fixture_.at("input.left"); }
  const torch::Tensor& right() const { return fixture_.at("input.right"); }

  Case fixture_;
  TisStereo network_{nullptr};
};

TEST_P(Parity, EvalIntermediatesAndOutputs) {
  network_->eval();
  torch::NoGradGuard no_grad;
  Trace trace;
  const FrameEncoding encoding = network_->encode(left(), right(), Outputs::kTraining, &trace);
  const Prediction prediction =
      network_->refine(encoding, nullptr, false, 3, Outputs::kTraining, &trace).prediction;
  for (int i = 0; i < 4; ++i) {
    expect_relative(trace.features_left[i], fixture_, "feature.out" + std::to_string(i));
  }
  expect_relative(trace.match_left, fixture_, "desc.match_left");
  expect_relative(trace.attended_volume, fixture_, "corr_feature_att.out");
  expect_relative(trace.geo_encoding_volume, fixture_, "cost_agg.geo_encoding_volume");
  expect_absolute(trace.init_disp, fixture_, "init_disp_quarter");
  for (int i = 0; i < 3; ++i) {
    expect_relative(trace.context.hidden[i], fixture_, "cnet.hidden" + std::to_string(i));
    expect_relative(trace.context.context[i], fixture_, "cnet.context" + std::to_string(i));
  }
  expect_relative(trace.geo_iter0, fixture_, "geo.iter0.features");
  expect_absolute(prediction.init_disparity, fixture_, "eval.init_disp_up");
  ASSERT_EQ(prediction.iterations.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    expect_absolute(prediction.iterations[i], fixture_, "eval.pred" + std::to_string(i));
  }
}

TEST_P(Parity, TestModeFourIterations) {
  network_->eval();
  torch::NoGradGuard no_grad;
  const Prediction prediction = network_->forward(left(), right(), 4, Outputs::kInference);
  ASSERT_EQ(prediction.iterations.size(), 1u);
  EXPECT_FALSE(prediction.init_disparity.defined());
  expect_absolute(prediction.final(), fixture_, "test.iters4");
}

// One training step as the official train_stereo.py takes it: train(), freeze_bn (BatchNorm3d
// keeps batch statistics), 3 iterations, sequence loss over 0 < gt < 192.
TEST_P(Parity, TrainingStepLossAndGradients) {
  network_->train();
  network_->freeze_batchnorm2d();
  network_->zero_grad();
  const Prediction prediction = network_->forward(left(), right(), 3, Outputs::kTraining);
  const torch::Tensor& gt = fixture_.at("input.gt_disparity");
  const torch::Tensor loss = sequence_loss(prediction, gt, (gt > 0).to(torch::kFloat32));
  loss.backward();
  expect_relative(loss.reshape({1}), fixture_, "train.loss");
  expect_absolute(prediction.init_disparity, fixture_, "train.init_disp_up");
  expect_absolute(prediction.final(), fixture_, "train.pred_last");
  const auto parameters = network_->named_parameters();
  int checked = 0;
  for (const auto& [key, value] : fixture_) {
    if (key.rfind("grad.", 0) != 0) continue;
    const std::string name = key.substr(5);
    ASSERT_TRUE(parameters.contains(name)) << "no parameter " << name;
    expect_relative(parameters[name].grad(), fixture_, key);
    ++checked;
  }
  EXPECT_EQ(checked, 12);
}

INSTANTIATE_TEST_SUITE_P(IgevFixtures, Parity, ::testing::Values("cones_64x128", "teddy_128x256"));

}  // namespace
}  // namespace tistsl::model
