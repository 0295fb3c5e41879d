// `tistsl protocol scared|hamlyn|synthetic` end to end: the real binary on miniature SCARED and
// Hamlyn releases rendered from the synthetic generator (tests/tools/mini_datasets.h) and on
// miniature generated videos, with tiny training stages (small preset, 64x96 crops, 1 step a
// stage) and few test frames.
#include <gtest/gtest.h>

#include <algorithm>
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
    const std::string dir = tistsl::testing::program_scratch_dir("protocol_scared") + "/release";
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

// Table III on 96x64 videos of 3 frames: one source, one training and one held-out video, two
// training seeds, every row trained for 1 step from the embedded checkpoint (so the confidence
// has both good and bad pixels to tell apart), and only the modes the tables compare.
std::string tiny_synthetic(int test_frames) {
  return R"({"protocol": "synthetic",
  "synthetic": {"width": 96, "height": 64, "source": {"frames": 3, "seeds": [1]},
                "train": {"frames": 3, "seeds": [2]},
                "test": {"frames": )" +
         std::to_string(test_frames) + R"(, "seeds": [5]}},
  "training": {"init": ")" +
         tistsl::testing::source_dir() +
         R"(/data/weights/tistsl_small_synthetic_int8.safetensors", "seeds": [0, 1],
    "common": {"batch": 1, "clip": 2, "crop": "64x96", "iters": 1, "threads": 1, "log_every": 1},
    "stages": [{"name": "P", "stage": "pretrain", "steps": 1},
      {"name": "R1", "stage": "i2v", "from": "P", "steps": 1, "no_video": true},
      {"name": "R2", "stage": "i2v", "from": "R1", "steps": 1, "keyframe_clips": true,
       "model": "student"},
      {"name": "R3", "stage": "i2v", "from": "P", "steps": 1, "no_fvp": true},
      {"name": "R4", "stage": "v2v", "from": "R2", "steps": 1, "no_stcfm": true},
      {"name": "R5", "stage": "v2v", "from": "R2", "steps": 1}]},
  "inference": {"iters": 1, "threads": 1, "window": 2},
  "methods": [{"name": "P", "weights": "P", "modes": ["ip", "fvp"]},
    {"name": "R1", "weights": "R1"},
    {"name": "R2", "weights": "R2", "modes": ["ip", "fvp", "bidirectional"]},
    {"name": "R3", "weights": "R3"}, {"name": "R4", "weights": "R4"},
    {"name": "R5", "weights": "R5", "modes": ["fvp", "bidirectional"]}, {"name": "SGBM"}]})";
}

std::size_t files_in(const std::string& dir) {
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(dir)) count += entry.is_regular_file() ? 1 : 0;
  return count;
}

// table.json without the timings, which say which run measured them.
nlohmann::json without_timings(nlohmann::json table) {
  table.erase("timings");
  table.erase("total_wall_s");
  return table;
}

void expect_table_three(const nlohmann::json& table) {
  EXPECT_EQ(table["seeds"].get<std::vector<int>>(), (std::vector<int>{0, 1}));
  EXPECT_EQ(table["folds"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"seed_0", "seed_1"}));
  EXPECT_EQ(table["test_sequences"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"seed_5"}));
  std::vector<std::string> rows;
  for (const auto& row : table["rows"].items()) rows.push_back(row.key());
  EXPECT_EQ(rows, (std::vector<std::string>{"P", "R1", "R2", "R3", "R4", "R5", "SGBM"}));
  EXPECT_EQ(table["rows"]["R2"].size(), 3u);  // ip, fvp, bidirectional
  for (const auto& row : table["rows"].items()) {
    for (const auto& mode : row.value().items()) {
      for (const char* seed : {"seed_0", "seed_1"}) {
        const nlohmann::json& epe = mode.value()["EPE_px"]["per_seed"][seed];
        ASSERT_TRUE(epe.is_number()) << row.key() << " " << mode.key() << " " << seed;
        EXPECT_GE(epe.get<double>(), 0.0);
      }
      EXPECT_TRUE(mode.value()["TEPE_px"]["mean"].is_number()) << row.key() << " " << mode.key();
    }
  }
  const nlohmann::json& p = table["rows"]["P"]["fvp"];
  EXPECT_TRUE(p["one_run_for_every_seed"].get<bool>());  // P is trained once
  EXPECT_EQ(p["EPE_px"]["per_seed"]["seed_0"], p["EPE_px"]["per_seed"]["seed_1"]);
  EXPECT_FALSE(table["rows"]["R2"]["fvp"]["one_run_for_every_seed"].get<bool>());
  ASSERT_EQ(table["st_cfm"].size(), 2u);  // the bidirectional runs: R2 and R5
  for (const char* row : {"R2", "R5"}) {
    const nlohmann::json& stats = table["st_cfm"][row];
    for (const char* key :
         {"confidence_auroc", "confidence_mean", "confidence_low_pct", "error_gt1px_pct"}) {
      for (const char* seed : {"seed_0", "seed_1"}) {
        ASSERT_TRUE(stats[key]["per_seed"][seed].is_number()) << row << " " << key << " " << seed;
      }
    }
    EXPECT_GT(stats["confidence_auroc"]["mean"].get<double>(), 0.0) << row;
    EXPECT_LE(stats["confidence_auroc"]["mean"].get<double>(), 1.0) << row;
    EXPECT_LE(stats["confidence_mean"]["max"].get<double>(), 1.0) << row;
  }
  std::vector<std::string> labels;
  for (const auto& comparison : table["comparisons"]) {
    labels.push_back(comparison["label"].get<std::string>());
  }
  for (const char* label : {"R2 vs R1", "R2: FVP vs IP", "R5 vs R2", "R5 vs R4"}) {
    EXPECT_NE(std::find(labels.begin(), labels.end(), label), labels.end()) << label;
  }
  EXPECT_EQ(table["comparisons"][0]["EPE_px"]["pairs"], 2);  // (seed, video) pairs
  // R2 beats R1; FVP beats IP for P and R2; AUROC for R2 and R5; R4 and R5 no worse than R2;
  // one schedule.
  EXPECT_EQ(table["expectations"].size(), 8u);
}

TEST(ProtocolCommand, SyntheticTableThreeRunsEndToEnd) {
  const std::string out = tistsl::testing::scratch_dir("protocol_synthetic_run") + "/out";
  const std::string config = write_config("synthetic.json", tiny_synthetic(3));
  const CommandResult run = run_tistsl("protocol synthetic --config " + config + " --out " + out);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json table = nlohmann::json::parse(read_text(out + "/table.json"));
  expect_table_three(table);
  // Generated data: one keyframe label per training video, flow for TEPE on the held-out one.
  EXPECT_EQ(files_in(out + "/data/train/seed_2/disparity"), 1u);
  EXPECT_EQ(files_in(out + "/data/test/seed_5/disparity"), 3u);
  EXPECT_EQ(files_in(out + "/ground_truth/seed_0/seed_5/flow"), 2u);
  // P once for both seeds, the rows per seed with that seed, runs of P once.
  EXPECT_TRUE(fs::exists(out + "/train/shared/P/weights.safetensors"));
  EXPECT_FALSE(fs::exists(out + "/train/seed_0/P"));
  EXPECT_FALSE(fs::exists(out + "/runs/P_fvp/seed_1"));
  const nlohmann::json r2 = nlohmann::json::parse(read_text(out + "/train/seed_1/R2/train.json"));
  EXPECT_EQ(r2["seed"], 1);
  EXPECT_EQ(r2["init"], out + "/train/seed_1/R1/weights.safetensors");  // R2 from R1
  EXPECT_EQ(r2["keyframe_clips"], true);
  const nlohmann::json r5 = nlohmann::json::parse(read_text(out + "/train/seed_0/R5/train.json"));
  EXPECT_EQ(r5["init"], out + "/train/seed_0/R2/student.safetensors");  // R2's "model"
  EXPECT_NE(read_text(out + "/eval/R5_bidirectional.json").find("confidence_auroc"),
            std::string::npos);
  std::vector<std::string> steps;
  for (const auto& step : table["timings"]) steps.push_back(step["step"].get<std::string>());
  for (const char* step : {"data/source/seed_1", "data/test/seed_5", "train/shared/P",
                           "train/seed_1/R5", "runs/R5_bidirectional/seed_1/seed_5"}) {
    EXPECT_NE(std::find(steps.begin(), steps.end(), step), steps.end()) << step;
  }
  const std::string markdown = read_text(out + "/table.md");
  for (const char* part : {"## Table III (FVP output)", "| R5 | v2v | R2 | ✓ | ✓ | ✓ |",
                           "## ST-CFM statistics", "## Expectations", "## Timings"}) {
    EXPECT_NE(markdown.find(part), std::string::npos) << part << "\n" << markdown;
  }
  // A second run reuses the data, every training and every inference run.
  const CommandResult again = run_tistsl("protocol synthetic --config " + config + " --out " + out);
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(again.output.find(": training "), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("running into"), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find(": writing "), std::string::npos) << again.output;
  const nlohmann::json second = nlohmann::json::parse(read_text(out + "/table.json"));
  EXPECT_EQ(without_timings(second), without_timings(table));
  for (const auto& step : second["timings"]) EXPECT_FALSE(step["this_run"].get<bool>()) << step;
  // Data written with other options are not silently reused.
  const std::string longer = write_config("synthetic_longer.json", tiny_synthetic(4));
  const CommandResult other =
      run_tistsl("protocol synthetic --config " + longer + " --out " + out + " --dry-run");
  EXPECT_NE(other.status, 0);
  EXPECT_NE(
      other.output.find("data/test/seed_5': was written with frames 3, the config asks for 4"),
      std::string::npos)
      << other.output;
}

TEST(ProtocolCommand, SyntheticDryRunPrintsTheCommittedPlan) {
  const std::string out = tistsl::testing::scratch_dir("protocol_synthetic_dry") + "/out";
  const std::string committed = tistsl::testing::source_dir() + "/configs/protocol_synthetic.json";
  // The committed config names the embedded checkpoint relative to the repository root.
  const std::string init =
      tistsl::testing::source_dir() + "/data/weights/tistsl_small_synthetic_int8.safetensors";
  const CommandResult run = run_tistsl("protocol synthetic --config " + committed + " --out " +
                                       out + " --init " + init + " --seeds 4,5 --dry-run");
  ASSERT_EQ(run.status, 0) << run.output;
  for (const char* line :
       {"data/train/seed_201: would write 24 frames of 320x256 (target domain, frame 0 labelled)",
        "data/test/seed_304: would write", "fold seed_5:", "R5 (v2v): would train 60 steps",
        "/train/seed_5/R2/student.safetensors, seed 5", "R5 bidirectional on seed_304"}) {
    EXPECT_NE(run.output.find(line), std::string::npos) << line << "\n" << run.output;
  }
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
  const std::string synthetic = tistsl::testing::source_dir() + "/configs/protocol_synthetic.json";
  expect_error("protocol scared --config " + synthetic, "key 'protocol' is 'synthetic'");
  expect_error("protocol synthetic --config " + synthetic + " --init /no/such.safetensors",
               "key 'training.init' names '/no/such.safetensors', which is not a file");
  expect_error("protocol synthetic --config " + synthetic + " --seeds 3,3 --dry-run",
               "key 'training.seeds' repeats seed 3");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace tistsl::tools
