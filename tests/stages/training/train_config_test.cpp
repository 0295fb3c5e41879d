#include "stages/training/train_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace tistsl::stages {
namespace {

TrainConfig base(const std::string& stage) {
  TrainConfig config;
  config.stage = stage;
  config.data = {"data"};
  config.out = "run";
  return config;
}

std::string error_of(const TrainConfig& config) {
  try {
    validate(config);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(TrainConfig, DefaultsOfEveryStageAreValid) {
  for (const char* stage : {"pretrain", "i2v", "v2v"}) EXPECT_EQ(error_of(base(stage)), "");
  EXPECT_EQ(stage_name(parse_training_stage("v2v")), "v2v");
  EXPECT_THROW(parse_training_stage("finetune"), std::invalid_argument);
}

TEST(TrainConfig, AblationSwitchesOnlyWhereTheyApply) {
  TrainConfig c = base("pretrain");
  c.no_fvp = true;
  EXPECT_NE(error_of(c).find("not pretrain"), std::string::npos);
  c = base("i2v");
  c.no_stcfm = true;
  EXPECT_NE(error_of(c).find("--no-stcfm applies to --stage v2v"), std::string::npos);
  c = base("i2v");
  c.no_video = true;
  EXPECT_EQ(error_of(c), "");
  c.no_fvp = true;
  EXPECT_NE(error_of(c), "");
  c = base("v2v");
  c.no_video = true;
  EXPECT_NE(error_of(c).find("--no-video applies to --stage i2v"), std::string::npos);
  c = base("v2v");
  c.no_fvp = true;
  c.no_stcfm = true;
  EXPECT_EQ(error_of(c), "");
}

TEST(TrainConfig, KeyframeClipsNeedVideoAndEnterTheIdentity) {
  for (const char* stage : {"pretrain", "i2v", "v2v"}) {
    TrainConfig c = base(stage);
    c.keyframe_clips = true;
    EXPECT_EQ(error_of(c), "") << stage;
    c.clip = 1;
    EXPECT_NE(error_of(c).find("--clip"), std::string::npos) << stage;
  }
  TrainConfig c = base("i2v");
  c.keyframe_clips = true;
  c.no_video = true;
  EXPECT_NE(error_of(c).find("--keyframe-clips trains on video"), std::string::npos);
  const TrainConfig plain = base("i2v");
  EXPECT_EQ(training_identity_json(plain).find("keyframe_clips"), std::string::npos);
  TrainConfig keyframes = plain;
  keyframes.keyframe_clips = true;
  EXPECT_THROW(check_resumable(training_identity_json(plain), keyframes, "ck"), std::runtime_error);
}

TEST(TrainConfig, FullFrameTeacherNeedsATeacherOnVideoAndEntersTheIdentity) {
  for (const char* stage : {"i2v", "v2v"}) {
    TrainConfig c = base(stage);
    c.full_frame_teacher = true;
    EXPECT_EQ(error_of(c), "") << stage;
  }
  TrainConfig c = base("pretrain");
  c.full_frame_teacher = true;
  EXPECT_NE(error_of(c).find("--full-frame-teacher applies to --stage i2v or v2v"),
            std::string::npos);
  c = base("i2v");
  c.full_frame_teacher = true;
  c.no_video = true;
  EXPECT_NE(error_of(c).find("which --no-video leaves out"), std::string::npos);
  const TrainConfig plain = base("i2v");
  EXPECT_EQ(training_identity_json(plain).find("full_frame_teacher"), std::string::npos);
  TrainConfig whole = plain;
  whole.full_frame_teacher = true;
  EXPECT_NE(training_identity_json(whole).find("\"full_frame_teacher\":true"), std::string::npos);
  EXPECT_THROW(check_resumable(training_identity_json(plain), whole, "ck"), std::runtime_error);
  EXPECT_TRUE(augment_options(whole).full_frame_teacher);
  EXPECT_FALSE(augment_options(plain).full_frame_teacher);
}

TEST(TrainConfig, UpdateBnStatisticsIsForFineTuningAndEntersTheIdentityOnlyWhenSet) {
  TrainConfig c = base("pretrain");
  c.update_bn_statistics = true;
  EXPECT_NE(error_of(c).find("--update-bn-statistics applies to --stage i2v or v2v"),
            std::string::npos);
  for (const char* stage : {"i2v", "v2v"}) {
    TrainConfig fine = base(stage);
    fine.update_bn_statistics = true;
    EXPECT_EQ(error_of(fine), "") << stage;
  }
  const TrainConfig plain = base("i2v");
  EXPECT_EQ(training_identity_json(plain).find("update_bn_statistics"), std::string::npos);
  TrainConfig updating = plain;
  updating.update_bn_statistics = true;
  EXPECT_NE(training_identity_json(updating).find("\"update_bn_statistics\":true"),
            std::string::npos);
  EXPECT_THROW(check_resumable(training_identity_json(plain), updating, "ck"), std::runtime_error);
}

TEST(TrainConfig, WarmStartIsCheckedAndEntersTheIdentityOnlyWhenSet) {
  TrainConfig c = base("i2v");
  EXPECT_EQ(training_identity_json(c).find("warm_start"), std::string::npos);
  for (const double good : {0.0, 0.5, 1.0}) {
    c.warm_start = good;
    EXPECT_EQ(error_of(c), "") << good;
  }
  EXPECT_NE(training_identity_json(c).find("\"warm_start\":1.0"), std::string::npos)
      << training_identity_json(c);
  EXPECT_THROW(check_resumable(training_identity_json(base("i2v")), c, "ck"), std::runtime_error);
  for (const double bad : {-0.5, 1.5, std::nan("")}) {
    c.warm_start = bad;
    EXPECT_NE(error_of(c).find("--warm-start must be in [0, 1]"), std::string::npos) << bad;
  }
}

TEST(TrainConfig, TemporalFilterIsCheckedAndEntersTheIdentityOnlyWhenSet) {
  TrainConfig c = base("i2v");
  EXPECT_EQ(training_identity_json(c).find("temporal_filter"), std::string::npos);
  c.temporal_filter = 0.5;
  c.temporal_filter_px = 2.0;
  EXPECT_EQ(error_of(c), "");
  const std::string identity = training_identity_json(c);
  EXPECT_NE(identity.find("\"temporal_filter\":0.5"), std::string::npos) << identity;
  EXPECT_NE(identity.find("\"temporal_filter_px\":2.0"), std::string::npos) << identity;
  EXPECT_THROW(check_resumable(training_identity_json(base("i2v")), c, "ck"), std::runtime_error);
  for (const double bad : {-0.5, 1.5, std::nan("")}) {
    c.temporal_filter = bad;
    EXPECT_NE(error_of(c).find("--temporal-filter must be in [0, 1]"), std::string::npos) << bad;
  }
  c.temporal_filter = 0.5;
  for (const double bad : {0.0, -2.0, std::nan("")}) {
    c.temporal_filter_px = bad;
    EXPECT_NE(error_of(c).find("--temporal-filter-px must be > 0"), std::string::npos) << bad;
  }
}

TEST(TrainConfig, RejectsBadNumbers) {
  const auto with = [](auto change) {
    TrainConfig c = base("v2v");
    change(c);
    return error_of(c);
  };
  EXPECT_NE(with([](TrainConfig& c) { c.steps = 0; }).find("--steps"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.batch = 0; }).find("--batch"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.clip = 1; }).find("--clip"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.crop_width = 100; }).find("--crop"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.momentum = 1.5; }).find("--momentum"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.eps = 0; }).find("--eps"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.tau = -1; }).find("--tau"), std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.stop_after = 2000; }).find("--stop-after"),
            std::string::npos);
  EXPECT_NE(with([](TrainConfig& c) { c.out.clear(); }).find("--out"), std::string::npos);
}

TEST(TrainConfig, ParsesCrop) {
  TrainConfig c;
  parse_crop("64x96", c);
  EXPECT_EQ(c.crop_height, 64);
  EXPECT_EQ(c.crop_width, 96);
  EXPECT_THROW(parse_crop("64", c), std::invalid_argument);
  EXPECT_THROW(parse_crop("64x-96", c), std::invalid_argument);
}

TEST(TrainConfig, ResumeRefusesOtherSettings) {
  const TrainConfig saved = base("i2v");
  TrainConfig same = saved;
  same.device = "cuda";  // not part of the identity
  same.threads = 3;
  same.stop_after = 10;
  EXPECT_NO_THROW(check_resumable(training_identity_json(saved), same, "ck"));
  TrainConfig other = saved;
  other.batch = 2;
  try {
    check_resumable(training_identity_json(saved), other, "ck");
    FAIL() << "a different batch was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("checkpoint 'ck': was written with batch = 4"),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(check_resumable("not json", saved, "ck"), std::runtime_error);
}

TEST(TrainConfig, NoAugmentLeavesAPlainCrop) {
  TrainConfig c = base("pretrain");
  c.augment = false;
  const AugmentOptions plain = augment_options(c);
  EXPECT_FALSE(plain.photometric);
  EXPECT_FALSE(plain.y_jitter);
  EXPECT_EQ(plain.stretch_probability, 0.0);
  EXPECT_TRUE(augment_options(base("pretrain")).photometric);
}

}  // namespace
}  // namespace tistsl::stages
