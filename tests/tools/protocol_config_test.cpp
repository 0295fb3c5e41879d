// The protocol configuration: the committed configs carry the paper's settings, and every bad key
// or value fails with one line naming the file and the key.
#include "tools/protocol/protocol_config.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/test_paths.h"

namespace tistsl::tools {
namespace {

const char* kMinimal = R"({"protocol": "scared", "methods": [{"name": "SGBM"}]})";

// The error of parsing `text`, which must fail.
std::string error_of(const std::string& text) {
  try {
    parse_protocol_config(text, "bad.json");
  } catch (const std::exception& error) {
    return error.what();
  }
  ADD_FAILURE() << "no error for " << text;
  return "";
}

void expect_one_line_naming(const std::string& text, const std::string& key) {
  const std::string message = error_of(text);
  EXPECT_EQ(message.rfind("config 'bad.json': ", 0), 0u) << message;
  EXPECT_NE(message.find(key), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(ProtocolConfig, CommittedScaredConfigHasThePaperSettings) {
  const ProtocolConfig c =
      read_protocol_config(tistsl::testing::source_dir() + "/configs/protocol_scared.json");
  EXPECT_EQ(c.protocol, "scared");
  EXPECT_EQ(c.subjects, (std::vector<int>{1, 2, 3, 6, 7}));
  EXPECT_EQ(c.test_frames, 60u);
  ASSERT_EQ(c.training.stages.size(), 3u);
  EXPECT_EQ(c.training.stages[0].train.stage, "pretrain");
  EXPECT_EQ(c.training.stages[0].train.steps, 200000);
  EXPECT_EQ(c.training.stages[2].train.stage, "v2v");
  for (const ProtocolStage& stage : c.training.stages) {
    EXPECT_EQ(stage.train.batch, 4);
    EXPECT_EQ(stage.train.clip, 4);
    EXPECT_EQ(stage.train.iters, 22);
    EXPECT_DOUBLE_EQ(stage.train.lr, 2e-4);
    EXPECT_DOUBLE_EQ(stage.train.eps, 10.0);
    EXPECT_DOUBLE_EQ(stage.train.tau, 1.0);
  }
  EXPECT_EQ(c.inference.iters, 12);
  EXPECT_EQ(c.methods.front().mode, stages::InferenceMode::kBidirectional);
  EXPECT_EQ(c.methods.front().weights, "v2v");
}

TEST(ProtocolConfig, CommittedHamlynConfigTestsFiveHundredFrames) {
  const ProtocolConfig c =
      read_protocol_config(tistsl::testing::source_dir() + "/configs/protocol_hamlyn.json");
  EXPECT_EQ(c.protocol, "hamlyn");
  EXPECT_EQ(c.test_frames, 500u);
  EXPECT_TRUE(c.exclude_sequences.empty());  // the paper names none, only a resolution
  ASSERT_EQ(c.exclude_sizes.size(), 1u);
  EXPECT_EQ(c.exclude_sizes[0], (std::vector<int>{288, 770}));
}

TEST(ProtocolConfig, DefaultsFollowTheProtocol) {
  const ProtocolConfig c = parse_protocol_config(kMinimal, "ok.json");
  EXPECT_EQ(c.test_frames, 60u);
  EXPECT_EQ(c.methods[0].matcher, stages::sgbm_matcher());
  EXPECT_EQ(c.inference.precision, stages::Precision::kFloat32);
  EXPECT_FALSE(c.inference.device.gpu());
  EXPECT_TRUE(c.training.stages.empty());
}

TEST(ProtocolConfig, BadKeysAndValuesFailWithOneLine) {
  expect_one_line_naming("{", "not valid JSON");
  expect_one_line_naming(R"({"protocol": "kitti", "methods": []})", "key 'protocol'");
  expect_one_line_naming(R"({"protocol": "scared", "methds": []})", "key 'methds'");
  expect_one_line_naming(R"({"protocol": "scared", "methods": []})", "key 'methods'");
  expect_one_line_naming(R"({"protocol": "scared", "test_frames": 0, "methods": [{"name": "a"}]})",
                         "key 'test_frames'");
  expect_one_line_naming(
      R"({"protocol": "scared", "methods": [{"name": "a", "mode": "sideways"}]})",
      "key 'methods[0].mode'");
  expect_one_line_naming(R"({"protocol": "scared", "methods": [{"name": "a"}, {"name": "a"}]})",
                         "key 'methods[1].name'");
  expect_one_line_naming(R"({"protocol": "scared", "methods": [{"name": "a", "weights": "v2v"}]})",
                         "key 'methods[0].weights'");
  expect_one_line_naming(R"({"protocol": "scared", "methods": [{"name": "a", "matcher": "tis"}]})",
                         "key 'methods[0].weights'");
  expect_one_line_naming(R"({"protocol": "scared", "folds": [4], "methods": [{"name": "a"}]})",
                         "key 'folds'");
}

// Matcher, device and precision are typed as the config is read, each with its one rule; a
// plugin's matcher name is kept for the registry, which knows the plugins, to check.
TEST(ProtocolConfig, MatcherDeviceAndPrecisionAreTypedWhereTheyAreRead) {
  const ProtocolConfig c = parse_protocol_config(
      R"({"protocol": "scared", "methods": [{"name": "a", "matcher": "table"},
          {"name": "b", "weights": "w.safetensors"}],
          "inference": {"device": "cuda:1", "precision": "bf16"}})",
      "ok.json");
  EXPECT_EQ(c.methods[0].matcher.kind, stages::MatcherKind::kPlugin);
  EXPECT_EQ(stages::matcher_choice_name(c.methods[0].matcher), "table");
  EXPECT_TRUE(c.methods[1].matcher.network());
  EXPECT_EQ(c.methods[1].mode, stages::InferenceMode::kForward);
  EXPECT_EQ(c.inference.device.index, 1);
  EXPECT_EQ(c.inference.precision, stages::Precision::kBFloat16);
  const auto with = [](const std::string& inference) {
    return R"({"protocol": "scared", "methods": [{"name": "a"}], "inference": )" + inference + "}";
  };
  EXPECT_EQ(error_of(with(R"({"device": "tpu"})")),
            "config 'bad.json': key 'inference.device' must be cpu, cuda or cuda:N, got 'tpu'");
  EXPECT_EQ(error_of(with(R"({"precision": "auto"})")),
            "config 'bad.json': key 'inference.precision' must be fp32 or bf16, got 'auto'");
  EXPECT_EQ(error_of(R"({"protocol": "scared", "methods": [{"name": "a", "matcher": ""}]})"),
            "config 'bad.json': key 'methods[0].matcher' must be auto, tis, sgbm or a plugin "
            "matcher's name, got ''");
  expect_one_line_naming(R"({"protocol": "scared", "methods": [{"name": "a", "matcher": "auto"}]})",
                         "key 'methods[0].matcher' must be tis, sgbm");
}

TEST(ProtocolConfig, BadTrainingStagesFailWithOneLine) {
  const auto with_stages = [](const std::string& stages) {
    return R"({"protocol": "scared", "methods": [{"name": "a"}], "training": {"stages": [)" +
           stages + "]}}";
  };
  expect_one_line_naming(with_stages(R"({"stage": "pretrain", "stpes": 3})"),
                         "key 'training.stages[0].stpes'");
  expect_one_line_naming(with_stages(R"({"stage": "pretrain", "steps": -3})"),
                         "key 'training.stages[0].steps'");
  expect_one_line_naming(with_stages(R"({"stage": "warmup", "steps": 3})"),
                         "key 'training.stages[0].stage'");
  expect_one_line_naming(with_stages(R"({"stage": "pretrain", "steps": 3, "crop": "63x96"})"),
                         "key 'training.stages[0]' is not a valid training stage: --crop");
  expect_one_line_naming(with_stages(R"({"stage": "pretrain", "steps": 3, "crop": "big"})"),
                         "key 'training.stages[0].crop'");
  expect_one_line_naming(with_stages(R"({"stage": "pretrain", "steps": 3, "no_stcfm": true})"),
                         "key 'training.stages[0]'");
  expect_one_line_naming(with_stages(R"({"stage": "pretrain", "steps": 3, "lr": "fast"})"),
                         "key 'training.stages[0].lr'");
  expect_one_line_naming(with_stages(R"({"stage": "i2v", "steps": 3, "model": "teacher"})"),
                         "key 'training.stages[0].model' must be weights or student");
  expect_one_line_naming(
      with_stages(
          R"({"stage": "pretrain", "steps": 3}, {"stage": "i2v", "steps": 3, "data": ["x"]})"),
      "key 'training.stages[1].data'");
  expect_one_line_naming(
      with_stages(R"({"stage": "pretrain", "steps": 3}, {"stage": "pretrain", "steps": 3})"),
      "key 'training.stages'");
}

TEST(ProtocolConfig, GivenWeightsStandInForTraining) {
  const ProtocolConfig c = parse_protocol_config(
      R"({"protocol": "scared", "weights": {"subject_1": {"v2v": "w1.safetensors"}},
          "methods": [{"name": "TiS-TSL", "weights": "v2v"}]})",
      "ok.json");
  EXPECT_EQ(given_weights(c, "subject_1", "v2v"), "w1.safetensors");
  EXPECT_EQ(given_weights(c, "subject_2", "v2v"), "");
  expect_one_line_naming(
      R"({"protocol": "scared", "weights": {"subject_1": {"v3v": "w"}},
          "methods": [{"name": "a"}]})",
      "key 'weights.subject_1.v3v'");
}

}  // namespace
}  // namespace tistsl::tools

namespace tistsl::tools {
namespace {

// A synthetic config with the training stages `stages`, the methods `methods`, the synthetic
// block's keys `data` and the training block's keys `training` besides common and stages.
std::string synthetic_config(const std::string& stages, const std::string& methods,
                             const std::string& data = R"("width": 96, "height": 64,
      "source": {"seeds": [1]}, "train": {"seeds": [2]}, "test": {"seeds": [3]})",
                             const std::string& training = R"("seeds": [0, 1],)") {
  return R"({"protocol": "synthetic", "synthetic": {)" + data + R"(}, "training": {)" + training +
         R"( "common": {"clip": 2}, "stages": [)" + stages + R"(]}, "methods": [)" + methods + "]}";
}

const char* kTableThreeStages = R"(
    {"name": "P", "stage": "pretrain", "steps": 3},
    {"name": "R1", "stage": "i2v", "from": "P", "steps": 2, "no_video": true},
    {"name": "R2", "stage": "i2v", "from": "P", "steps": 2},
    {"name": "R3", "stage": "i2v", "from": "P", "steps": 2, "no_fvp": true},
    {"name": "R4", "stage": "v2v", "from": "R2", "steps": 2, "no_stcfm": true},
    {"name": "R5", "stage": "v2v", "from": "R2", "steps": 2})";

TEST(ProtocolConfig, CommittedSyntheticConfigRunsTableThreeAtACpuBudget) {
  const ProtocolConfig c =
      read_protocol_config(tistsl::testing::source_dir() + "/configs/protocol_synthetic.json");
  EXPECT_EQ(c.protocol, "synthetic");
  EXPECT_EQ(c.synthetic.width, 320);
  EXPECT_EQ(c.synthetic.height, 256);
  EXPECT_GE(c.synthetic.test.seeds.size(), 4u);
  EXPECT_EQ(c.synthetic.test.frames, 24);
  EXPECT_EQ(c.synthetic.train.domain, "target");
  EXPECT_EQ(c.synthetic.source.domain, "source");
  EXPECT_GE(c.training.seeds.size(), 2u);
  EXPECT_EQ(c.training.init, "data/weights/source_pretrained_int8.safetensors");
  ASSERT_EQ(c.training.stages.size(), 6u);
  EXPECT_TRUE(c.training.stages[0].shared);  // P trains once, on the source videos
  for (std::size_t i = 1; i < c.training.stages.size(); ++i) {
    const ProtocolStage& stage = c.training.stages[i];
    EXPECT_FALSE(stage.shared) << stage.name;
    // R1 from P; R2 and R3 from R1, the teacher trained on the labels; R4 and R5 from R2.
    EXPECT_EQ(stage.from, i == 1 ? "P" : i <= 3 ? "R1" : "R2") << stage.name;
    EXPECT_EQ(stage.train.steps, c.training.stages[1].train.steps) << stage.name;
    EXPECT_DOUBLE_EQ(stage.train.lr, i <= 3 ? 2e-4 : 5e-5) << stage.name;
    EXPECT_EQ(stage.train.keyframe_clips, i >= 2) << stage.name;
    // The video rows: a slow teacher, and the student is the row's model (seventh pilot).
    EXPECT_DOUBLE_EQ(stage.train.momentum, i >= 2 ? 0.999 : 0.9) << stage.name;
    EXPECT_EQ(stage.student_model, i >= 2) << stage.name;
    EXPECT_FALSE(stage.train.update_bn_statistics) << stage.name;
    EXPECT_EQ(stage.train.dataset, "directory") << stage.name;
  }
  EXPECT_EQ(c.inference.iters, 12);
  ASSERT_EQ(c.methods.size(), 19u);  // 6 rows x 3 modes and SGBM
  EXPECT_EQ(c.methods[4].name, "R1 fvp");
  EXPECT_EQ(c.methods[4].row, "R1");
  EXPECT_EQ(c.methods[5].mode, stages::InferenceMode::kBidirectional);
  EXPECT_EQ(c.methods.back().matcher, stages::sgbm_matcher());
}

TEST(ProtocolConfig, StagesChainUnlessFromSaysOtherwise) {
  const ProtocolConfig chain = parse_protocol_config(
      R"({"protocol": "scared", "methods": [{"name": "a", "weights": "v2v"}], "training":
          {"stages": [{"stage": "pretrain", "steps": 1}, {"stage": "i2v", "steps": 1},
                      {"stage": "v2v", "steps": 1}]}})",
      "ok.json");
  EXPECT_EQ(chain.training.stages[0].name, "pretrain");
  EXPECT_EQ(chain.training.stages[0].from, "init");
  EXPECT_EQ(chain.training.stages[2].from, "i2v");
  EXPECT_EQ(chain.training.stages[1].train.dataset, "scared");
  const ProtocolConfig graph = parse_protocol_config(
      synthetic_config(kTableThreeStages, R"({"name": "R5", "weights": "R5"})"), "ok.json");
  EXPECT_EQ(graph.training.stages[4].from, "R2");
  EXPECT_EQ(graph.training.stages[4].train.clip, 2);  // common keys reach every stage
  EXPECT_TRUE(graph.training.stages[4].train.no_stcfm);
  EXPECT_EQ(graph.training.seeds, (std::vector<uint64_t>{0, 1}));
  EXPECT_EQ(graph.test_frames, 0u);  // every frame of the generated videos
}

TEST(ProtocolConfig, EveryTrainConfigKeyReachesTheStages) {
  const ProtocolConfig c = parse_protocol_config(
      R"({"protocol": "scared", "methods": [{"name": "a", "weights": "i2v"}], "training": {
          "common": {"fusion_lr_scale": 0.1, "frame_augment": true, "momentum": 0.99,
                     "keyframe_clips": true, "full_frame_teacher": true,
                     "update_bn_statistics": true},
          "stages": [{"stage": "i2v", "steps": 1, "fusion_lr_scale": 0.5, "seed": 7,
                      "model": "student"}]}})",
      "ok.json");
  const stages::TrainConfig& t = c.training.stages[0].train;
  EXPECT_DOUBLE_EQ(t.fusion_lr_scale, 0.5);  // the stage's own key wins over common
  EXPECT_TRUE(t.frame_augment);
  EXPECT_TRUE(t.keyframe_clips);
  EXPECT_TRUE(t.full_frame_teacher);
  EXPECT_TRUE(t.update_bn_statistics);
  EXPECT_DOUBLE_EQ(t.momentum, 0.99);
  EXPECT_EQ(t.seed, 7u);
  EXPECT_TRUE(c.training.stages[0].student_model);
}

TEST(ProtocolConfig, ModesListStandsForOneMethodPerMode) {
  const ProtocolConfig c = parse_protocol_config(
      synthetic_config(kTableThreeStages,
                       R"({"name": "R2", "weights": "R2", "modes": ["ip", "bidirectional"]},
                          {"name": "SGBM"})"),
      "ok.json");
  ASSERT_EQ(c.methods.size(), 3u);
  EXPECT_EQ(c.methods[0].name, "R2 ip");
  EXPECT_EQ(c.methods[1].name, "R2 bidirectional");
  EXPECT_EQ(c.methods[1].row, "R2");
  EXPECT_EQ(c.methods[1].entry, 0u);
  EXPECT_EQ(c.methods[2].name, "SGBM");
  EXPECT_EQ(c.methods[2].row, "SGBM");
}

TEST(ProtocolConfig, GivenWeightsForAllFoldsStandInForAStage) {
  const ProtocolConfig c = parse_protocol_config(
      R"({"protocol": "synthetic", "synthetic": {"train": {"seeds": [2]}, "test": {"seeds": [3]}},
          "training": {"seeds": [0], "stages": [{"name": "P", "stage": "pretrain", "steps": 1}]},
          "weights": {"all": {"P": "p.safetensors"}, "seed_7": {"P": "p7.safetensors"}},
          "methods": [{"name": "P", "weights": "P"}]})",
      "ok.json");
  EXPECT_EQ(given_weights(c, "seed_0", "P"), "p.safetensors");
  EXPECT_EQ(given_weights(c, "seed_7", "P"), "p7.safetensors");  // a fold's own win
  EXPECT_TRUE(c.synthetic.source.seeds.empty());  // no source video needed: P is given
}

TEST(ProtocolConfig, BadSyntheticConfigsFailWithOneLine) {
  const char* r5 = R"({"name": "R5", "weights": "R5"})";
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5, R"("test": {"sedes": [3]})"),
                         "key 'synthetic.test.sedes' is not a known key");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5, R"("train": {"seeds": [2]})"),
                         "key 'synthetic.test.seeds' must list at least one seed");
  expect_one_line_naming(
      synthetic_config(
          kTableThreeStages, r5,
          R"("source": {"seeds": [1]}, "train": {"seeds": [2]}, "test": {"seeds": [2]})"),
      "key 'synthetic.test.seeds' holds seed 2, which synthetic.train.seeds also holds");
  expect_one_line_naming(
      synthetic_config(kTableThreeStages, r5, R"("train": {"seeds": [2]}, "test": {"seeds": [3]})"),
      "key 'synthetic.source.seeds' is empty, but stage 'P' trains on the source videos");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5,
                                          R"("source": {"seeds": [1]}, "train": {"seeds": [2],
                                             "domain": "mars"}, "test": {"seeds": [3]})"),
                         "key 'synthetic.train.domain'");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5,
                                          R"("source": {"seeds": [1]}, "train": {"seeds": [2],
                                             "frames": 1}, "test": {"seeds": [3]})"),
                         "key 'synthetic.train.frames' is 1, fewer than the 2-frame clips");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5,
                                          R"("source": {"seeds": [1]}, "train": {"seeds": [2]},
                                             "test": {"seeds": [3], "frames": 1})"),
                         "key 'synthetic.test.frames'");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5, R"("test": {"seeds": [3]},
                                             "width": 8)"),
                         "key 'synthetic.width'");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5, R"("source": {"seeds": [1]},
                                             "train": {"seeds": [2]}, "test": {"seeds": [3]})",
                                          ""),
                         "key 'training.seeds' must list at least one training seed");
  expect_one_line_naming(synthetic_config(kTableThreeStages, r5, R"("source": {"seeds": [1]},
                                             "train": {"seeds": [2]}, "test": {"seeds": [3]})",
                                          R"("seeds": [4, 4],)"),
                         "key 'training.seeds' repeats seed 4");
  expect_one_line_naming(R"({"protocol": "synthetic", "methods": [{"name": "SGBM"}]})",
                         "key 'synthetic' is required by protocol synthetic");
  expect_one_line_naming(R"({"protocol": "scared", "synthetic": {}, "methods": [{"name": "a"}]})",
                         "key 'synthetic' is only used by protocol synthetic");
  expect_one_line_naming(
      R"({"protocol": "scared", "training": {"seeds": [1]}, "methods": [{"name": "a"}]})",
      "key 'training.seeds' is only used by protocol synthetic");
}

TEST(ProtocolConfig, BadStageGraphsAndRowsFailWithOneLine) {
  const char* r5 = R"({"name": "R5", "weights": "R5"})";
  expect_one_line_naming(
      synthetic_config(R"({"name": "P", "stage": "pretrain", "steps": 1},
                          {"name": "R5", "stage": "v2v", "from": "R9", "steps": 1})",
                       r5),
      "key 'training.stages[1].from' names no stage listed before it ('R9'; it may name 'P', or "
      "'init')");
  expect_one_line_naming(
      synthetic_config(R"({"name": "R5", "stage": "v2v", "from": "R2", "steps": 1},
                          {"name": "R2", "stage": "i2v", "steps": 1})",
                       r5),
      "key 'training.stages[0].from' names no stage listed before it ('R2'");
  expect_one_line_naming(
      synthetic_config(R"({"name": "R2", "stage": "i2v", "steps": 1},
                          {"name": "P", "stage": "pretrain", "from": "R2", "steps": 1})",
                       r5),
      "key 'training.stages[1].from' makes the stage trained once for all folds, but it starts "
      "from 'R2'");
  expect_one_line_naming(
      synthetic_config(R"({"name": "init", "stage": "pretrain", "steps": 1})", r5),
      "key 'training.stages[0].name'");
  expect_one_line_naming(synthetic_config(R"({"name": "P", "stage": "pretrain", "steps": 1},
                                             {"name": "P", "stage": "i2v", "steps": 1})",
                                          r5),
                         "key 'training.stages' names stage 'P' twice");
  // A row named after Table III must train as that row.
  expect_one_line_naming(
      synthetic_config(kTableThreeStages, R"({"name": "R1", "weights": "R2"})"),
      "key 'methods[0].weights' gives row 'R1' (Table III: I2V on the keyframe "
      "labels only (no video)) the stage 'R2', which is i2v with no_video false");
  expect_one_line_naming(
      synthetic_config(kTableThreeStages, R"({"name": "SGBM"}, {"name": "R4", "weights": "R5"})"),
      "key 'methods[1].weights' gives row 'R4'");
  expect_one_line_naming(synthetic_config(kTableThreeStages, R"({"name": "X", "weights": "R9"})"),
                         "key 'methods[0].weights' names no training stage ('R9') and is not a "
                         ".safetensors file");
  expect_one_line_naming(
      synthetic_config(kTableThreeStages, R"({"name": "R2", "weights": "R2", "mode": "ip",
                                              "modes": ["fvp"]})"),
      "key 'methods[0].modes' and 'mode' exclude each other");
  expect_one_line_naming(synthetic_config(kTableThreeStages, R"({"name": "R2", "weights": "R2",
                                              "modes": ["fvp", "sideways"]})"),
                         "key 'methods[0].modes' must be ip, fvp or bidirectional, got 'sideways'");
  expect_one_line_naming(
      synthetic_config(kTableThreeStages, R"({"name": "R2", "weights": "R2", "modes": []})"),
      "key 'methods[0].modes' must list at least one mode");
}

}  // namespace
}  // namespace tistsl::tools
