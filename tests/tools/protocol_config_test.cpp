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
  EXPECT_EQ(c.methods.front().mode, "bidirectional");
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
  EXPECT_EQ(c.methods[0].matcher, "sgbm");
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
      R"({"protocol": "scared", "weights": {"subject_1": {"v3v": "w"}}, "methods": [{"name": "a"}]})",
      "key 'weights.subject_1.v3v'");
}

}  // namespace
}  // namespace tistsl::tools
