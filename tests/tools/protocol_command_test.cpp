// `tistsl protocol scared|hamlyn` end to end: the real binary on miniature SCARED and Hamlyn
// releases rendered from the synthetic generator (tests/tools/mini_datasets.h), with a tiny
// training chain (small preset, 64x96 crops, 1 step a stage) and few test frames.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/test_paths.h"
#include "tests/tools/mini_datasets.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

// Two subjects (dataset_1, dataset_2), one keyframe each, written once per test binary.
const std::string& mini_scared() {
  static const std::string root = [] {
    const std::string dir = tistsl::testing::scratch_dir("protocol_scared") + "/release";
    tistsl::testing::write_mini_scared(dir, {1, 2});
    return dir;
  }();
  return root;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The test training chain and inference: 1 step a stage, 1 GRU iteration, 1 thread (so that
// tests running side by side do not slow each other down).
std::string tiny_settings() {
  return R"(
  "training": {"preset": "small",
    "common": {"batch": 1, "clip": 2, "crop": "64x96", "iters": 1, "threads": 1, "log_every": 1},
    "stages": [{"stage": "pretrain", "steps": 1}, {"stage": "i2v", "steps": 1},
               {"stage": "v2v", "steps": 1}]},
  "inference": {"iters": 1, "threads": 1, "window": 2},)";
}

std::string write_config(const std::string& name, const std::string& body) {
  const std::string path = tistsl::testing::scratch_dir("protocol_config") + "/" + name;
  std::ofstream(path) << body;
  return path;
}

const char* kMethods = R"(
  "methods": [
    {"name": "TiS-TSL V2V+bidirectional", "weights": "v2v", "mode": "bidirectional"},
    {"name": "TiS-TSL V2V+FVP", "weights": "v2v", "mode": "fvp"},
    {"name": "TiS-TSL I2V+FVP", "weights": "i2v", "mode": "fvp"},
    {"name": "IP only", "weights": "pretrain", "mode": "ip"},
    {"name": "SGBM", "matcher": "sgbm"})";

// Every value of every method in every fold of table.json is a finite number.
void expect_finite_table(const nlohmann::json& table, std::size_t folds, std::size_t methods) {
  ASSERT_EQ(table["folds"].size(), folds);
  for (const auto& fold : table["folds"].items()) {
    ASSERT_EQ(fold.value().size(), methods) << fold.key();
    for (const auto& method : fold.value().items()) {
      for (const auto& value : method.value().items()) {
        ASSERT_TRUE(value.value().is_number())
            << fold.key() << " " << method.key() << " " << value.key() << " is " << value.value();
        EXPECT_TRUE(std::isfinite(value.value().get<double>()));
      }
    }
  }
}

TEST(ProtocolCommand, ScaredCrossValidationRunsEndToEnd) {
  const std::string out = tistsl::testing::scratch_dir("protocol_scared_run") + "/out";
  const std::string config =
      write_config("scared.json",
                   std::string(R"({"protocol": "scared", "subjects": [1, 2], "test_frames": 4,)") +
                       tiny_settings() + kMethods + "]}");
  const CommandResult run = run_tistsl("protocol scared --config " + config + " --root " +
                                       mini_scared() + " --out " + out);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json table = nlohmann::json::parse(read_text(out + "/table.json"));
  expect_finite_table(table, 2, 5);
  EXPECT_EQ(table["columns"].back(), "depth_MAE_mm");
  for (const char* fold : {"subject_1", "subject_2"}) {
    // SGBM on the synthetic frames: the ground truth conversion and the evaluation line up.
    EXPECT_LT(table["folds"][fold]["SGBM"]["EPE_px"].get<double>(), 2.0) << fold;
    EXPECT_LT(table["folds"][fold]["SGBM"]["depth_MAE_mm"].get<double>(), 5.0) << fold;
  }
  const auto& against = table["significance"]["against"];
  EXPECT_EQ(against.size(), 4u);
  EXPECT_TRUE(against["SGBM"]["frames"]["EPE_px"]["t_p"].is_number());
  const std::string markdown = read_text(out + "/table.md");
  EXPECT_NE(markdown.find("## Fold subject_2"), std::string::npos) << markdown;
  EXPECT_NE(read_text(out + "/report.html").find("<img"), std::string::npos);
  const nlohmann::json sgbm = nlohmann::json::parse(read_text(out + "/eval/SGBM.json"));
  EXPECT_EQ(sgbm["folds"].size(), 2u);
  EXPECT_TRUE(fs::exists(out + "/train/subject_1/v2v/weights.safetensors"));
  // A second run reuses every trained stage and inference run.
  const CommandResult again = run_tistsl("protocol scared --config " + config + " --root " +
                                         mini_scared() + " --out " + out);
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(again.output.find(": training "), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("running into"), std::string::npos) << again.output;
  EXPECT_EQ(nlohmann::json::parse(read_text(out + "/table.json")), table);
}

TEST(ProtocolCommand, HamlynGeneralisationRunsEndToEnd) {
  const std::string root = tistsl::testing::scratch_dir("protocol_hamlyn") + "/hamlyn";
  tistsl::testing::write_mini_hamlyn(root, {"rectified01", "rectified02"});
  tistsl::testing::MiniDatasetOptions other_size;
  other_size.width = 96;
  other_size.height = 64;
  tistsl::testing::write_mini_hamlyn(root, {"rectified03"}, other_size);
  const std::string out = tistsl::testing::scratch_dir("protocol_hamlyn_run") + "/out";
  const std::string config = write_config(
      "hamlyn.json", std::string(R"({"protocol": "hamlyn", "subjects": [1, 2], "test_frames": 3,
                      "exclude_sizes": [[64, 96]], "exclude_sequences": ["rectified02"],)") +
                         tiny_settings() + R"("methods": [
            {"name": "TiS-TSL V2V+FVP", "weights": "v2v"}, {"name": "SGBM"},
            {"name": "SGBM+median", "post": ["temporal_median"]}]})");
  const CommandResult run =
      run_tistsl("protocol hamlyn --config " + config + " --root " + root + " --train-root " +
                 mini_scared() + " --out " + out + " --plugin " + TISTSL_TEMPORAL_MEDIAN_PLUGIN);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json table = nlohmann::json::parse(read_text(out + "/table.json"));
  expect_finite_table(table, 1, 3);
  EXPECT_LT(table["folds"]["all"]["SGBM"]["EPE_px"].get<double>(), 2.0);
  const nlohmann::json eval = nlohmann::json::parse(read_text(out + "/eval/SGBM_median.json"));
  ASSERT_EQ(eval["sequences"].size(), 1u);  // rectified02 by name, rectified03 by size excluded
  EXPECT_TRUE(eval["sequences"].contains("all/rectified01"));  // FOLD/SEQUENCE
  EXPECT_TRUE(fs::exists(out + "/report.html"));
}

TEST(ProtocolCommand, DryRunPrintsThePlanAndWritesNothing) {
  const std::string out = tistsl::testing::scratch_dir("protocol_dry") + "/out";
  const std::string config =
      write_config("dry.json", std::string(R"({"protocol": "scared", "subjects": [1, 2],)") +
                                   tiny_settings() + kMethods + "]}");
  const CommandResult run = run_tistsl("protocol scared --config " + config + " --root " +
                                       mini_scared() + " --out " + out + " --dry-run");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("fold subject_2"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("v2v: would train 1 steps"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(ProtocolCommand, BadConfigOrDataFailsWithOneLine) {
  const std::string out = tistsl::testing::scratch_dir("protocol_bad") + "/out";
  const auto expect_error = [&out](const std::string& args, const std::string& text) {
    const CommandResult run = run_tistsl(args + " --out " + out);
    EXPECT_NE(run.status, 0) << run.output;
    EXPECT_EQ(run.output.rfind("error: ", 0), 0u) << run.output;
    EXPECT_EQ(run.output.find('\n'), run.output.size() - 1) << run.output;
    EXPECT_NE(run.output.find(text), std::string::npos) << run.output;
  };
  const std::string typo = write_config(
      "typo.json", R"({"protocol": "scared", "methods": [{"name": "a", "mdoe": "ip"}]})");
  expect_error("protocol scared --config " + typo + " --root " + mini_scared(),
               "config '" + typo + "': key 'methods[0].mdoe' is not a known key");
  const std::string sgbm =
      write_config("sgbm.json", R"({"protocol": "scared", "methods": [{"name": "SGBM"}]})");
  expect_error("protocol hamlyn --config " + sgbm, "key 'protocol' is 'scared'");
  expect_error("protocol scared --config " + sgbm + " --root " + mini_scared(),
               "has no dataset_3 folder");
  const std::string committed = tistsl::testing::source_dir() + "/configs/protocol_scared.json";
  expect_error("protocol scared --config " + committed + " --root " + mini_scared() +
                   " --subjects 1,2 --dry-run",
               "key 'training.stages[0].data' is empty but dataset is 'sceneflow'");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace tistsl::tools
