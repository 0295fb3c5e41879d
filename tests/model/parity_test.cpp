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
// The gradients that reach the cost volumes (the feature network, stem_2, corr_stem, cost_agg)
// sum many cancelling terms and carry float32 rounding of up to about 1%: in float64 our cones
// gradients match the official float32 ones to 1e-5 while our float32 ones differ by up to
// 9e-3, and on teddy our float32 and float64 gradients agree with each other and differ from
// the official float32 ones by up to 5e-3. ParityFloat64 holds the math to 5e-4 in float64; in
// float32 these keys get this tolerance.
constexpr double kVolumeGradientTolerance = 2e-2;

bool reaches_the_volume_through_rounding(const std::string& key) {
  for (const char* prefix :
       {"grad.feature.", "grad.stem_2.", "grad.corr_stem.", "grad.cost_agg."}) {
    if (key.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

using Case = std::map<std::string, torch::Tensor>;

// max |actual - expected| within tolerance * max |expected| (features, gradients).
void expect_relative(const torch::Tensor& actual, const Case& expected, const std::string& key,
                     double tolerance = kTolerance) {
  ASSERT_TRUE(expected.count(key)) << "fixture lacks " << key;
  const torch::Tensor& reference = expected.at(key);
  ASSERT_TRUE(actual.defined()) << key << " was not computed";
  ASSERT_EQ(actual.sizes(), reference.sizes()) << key;
  const double scale = reference.abs().max().item<double>();
  const double error = (actual.detach().to(torch::kDouble) - reference.to(torch::kDouble))
                           .abs()
                           .max()
                           .item<double>();
  EXPECT_LE(error, tolerance * std::max(scale, 1e-12))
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

// The layout inference runs in (network matcher, bench): same numbers within the tolerance.
TEST_P(Parity, TestModeFourIterationsChannelsLast) {
  network_->eval();
  network_->set_channels_last(true);
  torch::NoGradGuard no_grad;
  const Prediction prediction = network_->forward(left(), right(), 4, Outputs::kInference);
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
    const bool rounding = reaches_the_volume_through_rounding(key);
    expect_relative(parameters[name].grad(), fixture_, key,
                    rounding ? kVolumeGradientTolerance : kTolerance);
    ++checked;
  }
  EXPECT_EQ(checked, 12);
}

INSTANTIATE_TEST_SUITE_P(IgevFixtures, Parity, ::testing::Values("cones_64x128", "teddy_128x256"));

// The training step in float64 on cones: every gradient within 5e-4 of the official float32
// ones (measured: 2e-4 on cnet.conv1, 1e-5 or less elsewhere, against up to 9e-3 in float32),
// so the float32 tolerance above covers rounding and not a different computation.
TEST(ParityFloat64, TrainingStepGradientsMatchTheOfficialOnes) {
  const auto shared = tistsl::testing::shared_dir();
  if (!shared) GTEST_SKIP() << "../shared is absent: parity fixtures skipped";
  const std::string dir = *shared + "/fixtures/igev_parity/";
  const Case cones = read_safetensors(dir + "cones_64x128.safetensors").tensors;
  TisStereo network(TisOptions::official());
  ASSERT_TRUE(load_weights(*network, dir + "weights.safetensors").official_checkpoint);
  network->to(torch::kDouble);
  network->train();
  network->freeze_batchnorm2d();
  const torch::Tensor gt = cones.at("input.gt_disparity").to(torch::kDouble);
  const Prediction prediction =
      network->forward(cones.at("input.left").to(torch::kDouble),
                       cones.at("input.right").to(torch::kDouble), 3, Outputs::kTraining);
  sequence_loss(prediction, gt, (gt > 0).to(torch::kDouble)).backward();
  const auto parameters = network->named_parameters();
  int checked = 0;
  for (const auto& [key, value] : cones) {
    if (key.rfind("grad.", 0) != 0) continue;
    expect_relative(parameters[key.substr(5)].grad(), cones, key, 5e-4);
    ++checked;
  }
  EXPECT_EQ(checked, 12);
}

}  // namespace
}  // namespace tistsl::model
