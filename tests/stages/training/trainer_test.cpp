#include "stages/training/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "stages/training/training_losses.h"
#include "tests/stages/training/training_fixtures.h"

namespace tistsl::stages {
namespace {

using testing::kIters;
using testing::max_diff;
using testing::tiny_batch;
using testing::tiny_options;
using testing::tiny_student;

// The same student weights in every trainer of a test (fusion off identity).
Trainer make_trainer(TrainerOptions options) { return Trainer(options, tiny_student()); }

// sum_t sequence_loss(student clip prediction t, target t) computed outside the trainer.
double expected_clip_loss(Trainer& trainer, const ClipBatch& clips, model::Mode mode,
                          const std::vector<torch::Tensor>& targets,
                          const std::vector<torch::Tensor>& weights) {
  const auto predictions = trainer.student()->forward_clip(clips.student_left, clips.student_right,
                                                           mode, kIters, model::Outputs::kTraining);
  return clip_distillation_loss(predictions, targets, weights).item<double>();
}

TEST(Trainer, PretrainIsTheSupervisedSequenceLossWithoutTeacher) {
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kPretrain));
  EXPECT_FALSE(trainer.has_teacher());
  const TrainingBatch batch = tiny_batch(1);
  const LossTerms terms = trainer.student_loss(batch, trainer.teacher_targets(batch));
  const model::Prediction prediction = trainer.student()->forward(
      batch.pairs.left, batch.pairs.right, kIters, model::Outputs::kTraining);
  const double expected =
      model::sequence_loss(prediction, batch.pairs.disparity, batch.pairs.valid).item<double>();
  EXPECT_NEAR(terms.image.item<double>(), expected, 1e-5 * expected);
  EXPECT_EQ(terms.video.item<double>(), 0.0);
  EXPECT_TRUE(terms.epe.has_value());
  EXPECT_EQ(trainer.pairs_per_step(4, 4), 4);
}

TEST(Trainer, I2VAddsTheStudentFvpClipTermAgainstTeacherIp) {
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kI2V));
  const TrainingBatch batch = tiny_batch(2);
  const TeacherTargets targets = trainer.teacher_targets(batch);
  ASSERT_EQ(targets.disparity.size(), 2u);
  EXPECT_TRUE(targets.weight.empty());
  EXPECT_FALSE(targets.mean_confidence.has_value());
  for (int64_t t = 0; t < 2; ++t) {  // pseudo labels: the teacher's IP of the clean frame
    torch::NoGradGuard no_grad;
    const torch::Tensor ip =
        trainer.teacher()
            ->forward(batch.clips.teacher_left[t], batch.clips.teacher_right[t], kIters)
            .final();
    EXPECT_LT(max_diff(targets.disparity[t], ip), 1e-4);
  }
  const LossTerms terms = trainer.student_loss(batch, targets);
  const double video =
      expected_clip_loss(trainer, batch.clips, model::Mode::kForward, targets.disparity, {});
  EXPECT_NEAR(terms.video.item<double>(), video, 1e-5 * video);
  EXPECT_GT(terms.image.item<double>(), 0.0);
  EXPECT_NEAR(terms.total.item<double>(), terms.image.item<double>() + video, 1e-5 * video);
  EXPECT_EQ(trainer.pairs_per_step(4, 4), 4 + 16);
}

TEST(Trainer, NoVideoRemovesOnlyTheClipTerm) {
  Trainer full = make_trainer(tiny_options(TrainingStage::kI2V));
  TrainerOptions options = tiny_options(TrainingStage::kI2V);
  options.no_video = true;
  Trainer ablated = make_trainer(options);
  const TrainingBatch batch = tiny_batch(3);
  const LossTerms with_video = full.student_loss(batch, full.teacher_targets(batch));
  const TeacherTargets none = ablated.teacher_targets(batch);
  EXPECT_TRUE(none.disparity.empty());  // no teacher pass at all
  const LossTerms without = ablated.student_loss(batch, none);
  EXPECT_NEAR(without.image.item<double>(), with_video.image.item<double>(), 1e-6);
  EXPECT_EQ(without.video.item<double>(), 0.0);
  EXPECT_GT(with_video.video.item<double>(), 0.0);
  EXPECT_EQ(without.total.item<double>(), without.image.item<double>());
  EXPECT_EQ(ablated.pairs_per_step(4, 4), 4);
}

TEST(Trainer, NoFvpPutsTheStudentClipTermInImageMode) {
  Trainer full = make_trainer(tiny_options(TrainingStage::kI2V));
  TrainerOptions options = tiny_options(TrainingStage::kI2V);
  options.no_fvp = true;
  Trainer ablated = make_trainer(options);
  const TrainingBatch batch = tiny_batch(4);
  const TeacherTargets targets = ablated.teacher_targets(batch);
  const LossTerms ip_terms = ablated.student_loss(batch, targets);
  const LossTerms fvp_terms = full.student_loss(batch, targets);
  const double ip_video =
      expected_clip_loss(ablated, batch.clips, model::Mode::kImage, targets.disparity, {});
  EXPECT_NEAR(ip_terms.video.item<double>(), ip_video, 1e-5 * ip_video);
  EXPECT_GT(std::abs(fvp_terms.video.item<double>() - ip_video), 1e-4 * ip_video);
  EXPECT_NEAR(ip_terms.image.item<double>(), fvp_terms.image.item<double>(), 1e-6);
}

// A keyframe clip of the tiny batch's student views: ground truth on the last frame only, as a
// label-first video gives it.
ClipBatch keyframe_clip_of(const TrainingBatch& batch) {
  ClipBatch keyframes = batch.clips;
  const int64_t frames = keyframes.student_left.size(0);
  keyframes.disparity = torch::zeros({frames, 1, 1, 64, 96});
  keyframes.valid = torch::zeros({frames, 1, 1, 64, 96});
  keyframes.disparity[frames - 1] = batch.pairs.disparity;
  keyframes.valid[frames - 1] = 1.0;
  return keyframes;
}

TEST(Trainer, KeyframeClipsAddTheStudentFvpAgainstTheKeyframesGroundTruth) {
  TrainerOptions options = tiny_options(TrainingStage::kI2V);
  options.keyframe_clips = true;
  Trainer trainer = make_trainer(options);
  TrainingBatch batch = tiny_batch(8, 3);
  const TeacherTargets targets = trainer.teacher_targets(batch);
  const LossTerms without = trainer.student_loss(batch, targets);
  EXPECT_EQ(without.keyframe.item<double>(), 0.0);  // no keyframe clip in the batch
  batch.keyframes = keyframe_clip_of(batch);
  const LossTerms terms = trainer.student_loss(batch, targets);
  // The term is the sequence loss of the student's FVP on the keyframe, the only labelled frame.
  const auto predictions =
      trainer.student()->forward_clip(batch.keyframes.student_left, batch.keyframes.student_right,
                                      model::Mode::kForward, kIters, model::Outputs::kTraining);
  const double expected =
      model::sequence_loss(predictions.back(), batch.pairs.disparity, batch.pairs.valid)
          .item<double>();
  EXPECT_NEAR(terms.keyframe.item<double>(), expected, 1e-5 * expected);
  const double ip_last =
      model::sequence_loss(trainer.student()->forward(batch.keyframes.student_left[2],
                                                      batch.keyframes.student_right[2], kIters,
                                                      model::Outputs::kTraining),
                           batch.pairs.disparity, batch.pairs.valid)
          .item<double>();
  EXPECT_GT(std::abs(expected - ip_last), 1e-4 * expected);  // FVP, not IP, of the keyframe
  EXPECT_NEAR(terms.total.item<double>(),
              without.total.item<double>() + terms.keyframe.item<double>(), 1e-4 * expected);
  // It trains the fusion from the ground truth: the neighbour half of conv_f gets a gradient.
  const StepResult result = trainer.student_update(batch, targets);
  EXPECT_TRUE(result.has_keyframe_loss);
  EXPECT_NEAR(result.keyframe_loss, expected, 1e-4 * expected);
  EXPECT_GT(result.grad_norms.at("fusion"), 0.0);
  EXPECT_EQ(result.pairs, 1 + 3 + 3);
}

TEST(Trainer, V2VWeightsTheFvpDistillationByStCfm) {
  TrainerOptions options = tiny_options(TrainingStage::kV2V);
  Trainer trainer = make_trainer(options);
  const TrainingBatch batch = tiny_batch(5);
  const auto fvp = trainer.teacher_predict(batch.clips.teacher_left, batch.clips.teacher_right,
                                           model::Mode::kForward);
  const auto bvp = trainer.teacher_predict(batch.clips.teacher_left, batch.clips.teacher_right,
                                           model::Mode::kBackward);
  const TeacherTargets targets = trainer.teacher_targets(batch);
  ASSERT_EQ(targets.weight.size(), 2u);
  double sum = 0;
  for (int t = 0; t < 2; ++t) {
    EXPECT_LT(max_diff(targets.disparity[t], fvp[t]), 1e-5);
    EXPECT_LT(max_diff(targets.weight[t], st_cfm_weight(fvp[t], bvp[t], 10.0, 1.0)), 1e-6);
    sum += targets.weight[t].mean().item<double>();
  }
  ASSERT_TRUE(targets.mean_confidence.has_value());
  EXPECT_NEAR(*targets.mean_confidence, sum / 2, 1e-6);
  // The perturbed fusion makes the directions disagree somewhere, so W falls below its value
  // at full agreement, sigmoid(eps * tau).
  EXPECT_LT(targets.weight[1].min().item<double>(), 1.0 / (1.0 + std::exp(-10.0)) - 1e-6);
  const LossTerms terms = trainer.student_loss(batch, targets);
  const double expected = expected_clip_loss(trainer, batch.clips, model::Mode::kForward,
                                             targets.disparity, targets.weight);
  EXPECT_NEAR(terms.video.item<double>(), expected, 1e-5 * expected);
  EXPECT_EQ(terms.image.item<double>(), 0.0);
  EXPECT_FALSE(terms.epe.has_value());
}

TEST(Trainer, NoStcfmSetsTheWeightToOneAndSkipsBvp) {
  TrainerOptions options = tiny_options(TrainingStage::kV2V);
  options.no_stcfm = true;
  Trainer ablated = make_trainer(options);
  Trainer full = make_trainer(tiny_options(TrainingStage::kV2V));
  const TrainingBatch batch = tiny_batch(6);
  const TeacherTargets targets = ablated.teacher_targets(batch);
  const TeacherTargets weighted = full.teacher_targets(batch);
  EXPECT_TRUE(targets.weight.empty());
  EXPECT_FALSE(targets.mean_confidence.has_value());
  for (int t = 0; t < 2; ++t) EXPECT_EQ(max_diff(targets.disparity[t], weighted.disparity[t]), 0);
  const double unweighted = ablated.student_loss(batch, targets).video.item<double>();
  EXPECT_NEAR(
      unweighted,
      expected_clip_loss(ablated, batch.clips, model::Mode::kForward, targets.disparity, {}),
      1e-5 * unweighted);
  EXPECT_GT(unweighted, full.student_loss(batch, weighted).video.item<double>());
}

TEST(Trainer, EpsAndTauChangeOnlyTheWeights) {
  TrainerOptions options = tiny_options(TrainingStage::kV2V);
  options.eps = 5.0;
  options.tau = 3.0;
  Trainer tolerant = make_trainer(options);
  Trainer paper = make_trainer(tiny_options(TrainingStage::kV2V));
  const TrainingBatch batch = tiny_batch(7);
  const TeacherTargets a = tolerant.teacher_targets(batch);
  const TeacherTargets b = paper.teacher_targets(batch);
  const auto bvp = tolerant.teacher_predict(batch.clips.teacher_left, batch.clips.teacher_right,
                                            model::Mode::kBackward);
  for (int t = 0; t < 2; ++t) {
    EXPECT_EQ(max_diff(a.disparity[t], b.disparity[t]), 0.0);
    EXPECT_LT(max_diff(a.weight[t], st_cfm_weight(a.disparity[t], bvp[t], 5.0, 3.0)), 1e-6);
  }
  EXPECT_GT(*a.mean_confidence, *b.mean_confidence);  // a larger tau tolerates more
}

TEST(Trainer, StepUpdatesStudentByAdamWAndTeacherByEma) {
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kI2V));
  std::vector<torch::Tensor> teacher_before, student_before;
  for (const auto& p : trainer.teacher()->parameters()) teacher_before.push_back(p.clone());
  for (const auto& p : trainer.student()->parameters()) student_before.push_back(p.clone());
  const StepResult result = trainer.step(tiny_batch(8));
  EXPECT_EQ(trainer.step_count(), 1);
  EXPECT_DOUBLE_EQ(result.lr, trainer.schedule().lr_at(0));
  EXPECT_GT(result.grad_norm, 0.0);
  EXPECT_EQ(result.pairs, 1 + 2);
  const auto student = trainer.student()->parameters();
  const auto teacher = trainer.teacher()->parameters();
  double moved = 0, ema_error = 0;
  for (std::size_t i = 0; i < student.size(); ++i) {
    moved = std::max(moved, max_diff(student[i], student_before[i]));
    const torch::Tensor expected = 0.9 * teacher_before[i] + 0.1 * student[i];
    ema_error = std::max(ema_error, max_diff(teacher[i], expected));
  }
  EXPECT_GT(moved, 1e-5);
  EXPECT_LT(ema_error, 1e-6);
}

TEST(Trainer, TeacherPassesLeaveTheTeacherUntouched) {
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kV2V));
  std::vector<torch::Tensor> before;
  for (const auto& t : trainer.teacher()->buffers()) before.push_back(t.clone());
  const TrainingBatch batch = tiny_batch(9);
  trainer.teacher_targets(batch);
  const auto after = trainer.teacher()->buffers();
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_TRUE(torch::equal(before[i], after[i]));
  EXPECT_FALSE(trainer.teacher()->is_training());
  EXPECT_TRUE(trainer.student()->is_training());
  for (const auto& module : trainer.student()->modules(false)) {  // IGEV's freeze_bn
    if (module->as<torch::nn::BatchNorm2d>()) {
      EXPECT_FALSE(module->is_training());
    }
    if (module->as<torch::nn::BatchNorm3d>()) {
      EXPECT_TRUE(module->is_training());
    }
  }
}

// The running statistics of every BatchNorm3d of `net` (copies).
std::vector<torch::Tensor> batchnorm3d_statistics(const model::TisStereo& net) {
  std::vector<torch::Tensor> statistics;
  for (const auto& module : net->modules(false)) {
    if (auto* bn = module->as<torch::nn::BatchNorm3d>()) {
      statistics.push_back(bn->running_mean.clone());
      statistics.push_back(bn->running_var.clone());
    }
  }
  return statistics;
}

// Whether a step changed any of them, and whether every BatchNorm3d still trains on batch
// statistics.
bool step_moves_batchnorm3d_statistics(const TrainerOptions& options) {
  Trainer trainer = make_trainer(options);
  const std::vector<torch::Tensor> before = batchnorm3d_statistics(trainer.student());
  EXPECT_FALSE(before.empty());
  trainer.step(tiny_batch(10));
  const std::vector<torch::Tensor> after = batchnorm3d_statistics(trainer.student());
  for (const auto& module : trainer.student()->modules(false)) {
    if (module->as<torch::nn::BatchNorm3d>()) {
      EXPECT_TRUE(module->is_training());
    }
  }
  if (trainer.has_teacher()) {  // the teacher's statistics are the student's (ema_update)
    const std::vector<torch::Tensor> teacher = batchnorm3d_statistics(trainer.teacher());
    for (std::size_t i = 0; i < after.size(); ++i) EXPECT_TRUE(torch::equal(teacher[i], after[i]));
  }
  bool moved = false;
  for (std::size_t i = 0; i < before.size(); ++i) moved |= !torch::equal(before[i], after[i]);
  return moved;
}

TEST(Trainer, FineTuningHoldsTheBatchNorm3dRunningStatisticsUnlessAskedToUpdate) {
  EXPECT_TRUE(step_moves_batchnorm3d_statistics(tiny_options(TrainingStage::kPretrain)));
  EXPECT_FALSE(step_moves_batchnorm3d_statistics(tiny_options(TrainingStage::kI2V)));
  EXPECT_FALSE(step_moves_batchnorm3d_statistics(tiny_options(TrainingStage::kV2V)));
  TrainerOptions updating = tiny_options(TrainingStage::kI2V);
  updating.update_bn_statistics = true;
  EXPECT_TRUE(step_moves_batchnorm3d_statistics(updating));
  TrainConfig config;
  config.stage = "v2v";
  EXPECT_FALSE(trainer_options(config, torch::kCPU).update_bn_statistics);
  config.update_bn_statistics = true;
  EXPECT_TRUE(trainer_options(config, torch::kCPU).update_bn_statistics);
}

TEST(Trainer, GradientHookSeesGradientsBeforeClipping) {
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kPretrain));
  double hook_norm = -1;
  trainer.gradient_hook = [&](const std::vector<torch::Tensor>& parameters) {
    double sum = 0;
    for (const auto& p : parameters) {
      if (p.grad().defined()) sum += p.grad().pow(2).sum().item<double>();
    }
    hook_norm = std::sqrt(sum);
  };
  const StepResult result = trainer.step(tiny_batch(10));
  EXPECT_NEAR(hook_norm, result.grad_norm, 1e-4 * result.grad_norm);
}

TEST(Trainer, GradientNormsPerModuleGroupAddUpToTheTotal) {
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kI2V));
  const StepResult result = trainer.step(tiny_batch(11));
  double sum = 0;
  for (const auto& [group, norm] : result.grad_norms) sum += norm * norm;
  EXPECT_NEAR(std::sqrt(sum), result.grad_norm, 1e-4 * result.grad_norm);
  for (const char* group : {"fusion", "gru", "context", "feature", "volume", "upsample"}) {
    ASSERT_EQ(result.grad_norms.count(group), 1u) << group;
  }
  EXPECT_GT(result.grad_norms.at("fusion"), 0.0) << "the student's FVP clip term reaches it";
  EXPECT_GT(result.grad_norms.at("gru"), 0.0);
}

TEST(Trainer, ModuleGroupsFollowTheParameterNames) {
  EXPECT_EQ(module_group_of("fusion.0.conv_f.weight"), "fusion");
  EXPECT_EQ(module_group_of("update_block.gru04.convz.weight"), "gru");
  EXPECT_EQ(module_group_of("context_zqr_convs.0.weight"), "gru");
  EXPECT_EQ(module_group_of("cnet.conv1.weight"), "context");
  EXPECT_EQ(module_group_of("feature.conv4.weight"), "feature");
  EXPECT_EQ(module_group_of("stem_2.0.weight"), "feature");
  EXPECT_EQ(module_group_of("cost_agg.conv1.0.weight"), "volume");
  EXPECT_EQ(module_group_of("corr_stem.conv.weight"), "volume");
  EXPECT_EQ(module_group_of("spx_2_gru.conv1.weight"), "upsample");
  Trainer trainer = make_trainer(tiny_options(TrainingStage::kPretrain));
  for (const auto& item : trainer.student()->named_parameters()) {
    const std::string group = module_group_of(item.key());
    if (item.key().rfind("classifier", 0) == 0) {
      EXPECT_EQ(group, "volume");
    }
    if (item.key().rfind("desc", 0) == 0) {
      EXPECT_EQ(group, "feature");
    }
  }
}

// AdamW's first step moves every parameter by about lr (the update is m / sqrt(v) = sign(g)),
// so the fusion's first step is fusion_lr_scale times that of the rest.
TEST(Trainer, FusionLearningRateScaleMovesOnlyTheFusion) {
  auto first_step_moves = [](double scale) {
    TrainerOptions options = tiny_options(TrainingStage::kI2V);
    options.fusion_lr_scale = scale;
    options.weight_decay = 0.0;
    Trainer trainer = make_trainer(options);
    std::map<std::string, torch::Tensor> before;
    for (const auto& item : trainer.student()->named_parameters()) {
      before[item.key()] = item.value().clone();
    }
    trainer.step(tiny_batch(12));
    std::map<std::string, double> moved;
    for (const auto& item : trainer.student()->named_parameters()) {
      double& m = moved[module_group_of(item.key())];
      m = std::max(m, max_diff(item.value(), before[item.key()]));
    }
    return moved;
  };
  const auto plain = first_step_moves(1.0), scaled = first_step_moves(20.0);
  EXPECT_NEAR(scaled.at("fusion") / plain.at("fusion"), 20.0, 0.5);
  EXPECT_NEAR(scaled.at("gru"), plain.at("gru"), 1e-6);
  EXPECT_NEAR(scaled.at("feature"), plain.at("feature"), 1e-6);
}

}  // namespace
}  // namespace tistsl::stages
