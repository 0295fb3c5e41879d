// The CODD metrics against ../shared/fixtures/metrics, values made outside the project and checked
// against CODD's own evaluation code.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "stages/eval/folder_evaluation.h"
#include "stages/io/pfm.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

double relative_error(double value, double expected) {
  return std::abs(value - expected) / std::max(std::abs(expected), 1e-300);
}

// TEPE_r divides by |W(g_t) - g_{t-1}| + 0.001, and the fixtures hold pixels where the ground
// truth changes by 1e-5..2e-4 px, so it reacts to the last bit of the stored float32 values (see
// TepeRIsIllConditionedAtTheFixturesPrecision). The expected TEPE_r values agree with the stored
// files to 3.2e-4 relative at worst; the other five keys to 3.3e-8.
double tolerance(const std::string& key) { return key == "TEPE_r" ? 1e-3 : 1e-6; }

std::vector<fs::path> fixture_cases(const std::string& shared) {
  std::vector<fs::path> cases;
  for (const auto& entry : fs::directory_iterator(shared + "/fixtures/metrics")) {
    if (entry.is_directory() && fs::exists(entry.path() / "expected.json")) {
      cases.push_back(entry.path());
    }
  }
  std::sort(cases.begin(), cases.end());
  return cases;
}

void expect_values(const MetricValues& values, const nlohmann::json& expected,
                   const std::string& where) {
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    const std::string name = metric_keys()[key];
    const double want = expected.at(name).get<double>();
    const double got = metric_value(values, key);
    EXPECT_LE(relative_error(got, want), tolerance(name))
        << where << " " << name << ": got " << got << ", expected " << want;
  }
}

TEST(CoddFixtures, ReproduceEveryCasePerSequenceAndSummary) {
  TISTSL_REQUIRE_SHARED(shared);
  if (!fs::is_directory(shared + "/fixtures/metrics")) GTEST_SKIP() << "no metrics fixtures";
  const std::vector<fs::path> cases = fixture_cases(shared);
  ASSERT_FALSE(cases.empty()) << "no case in " << shared << "/fixtures/metrics";
  for (const fs::path& dir : cases) {
    const nlohmann::json expected = nlohmann::json::parse(std::ifstream(dir / "expected.json"));
    const std::string flow = fs::exists(dir / "flow") ? (dir / "flow").string() : "";
    const EvaluationResult result = evaluate_sequence_files(
        match_sequence_files((dir / "pred").string(), (dir / "gt").string(), flow), {});
    ASSERT_EQ(result.sequences.size(), expected.at("sequences").size()) << dir;
    for (const SequenceMetrics& sequence : result.sequences) {
      expect_values(sequence.values, expected.at("sequences").at(sequence.name),
                    dir.filename().string() + "/" + sequence.name);
    }
    expect_values(result.summary, expected.at("summary"), dir.filename().string() + " summary");
  }
}

// Moving every ground-truth value of one fixture sequence by one float32 step (far below any
// disparity accuracy) changes the five other keys by < 1e-6 but TEPE_r by more than 1e-5: the
// key is only as exact as the least significant bit of the stored files.
TEST(CoddFixtures, TepeRIsIllConditionedAtTheFixturesPrecision) {
  TISTSL_REQUIRE_SHARED(shared);
  const fs::path dir = fs::path(shared) / "fixtures/metrics/case3";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is absent";
  const std::vector<SequenceFiles> files =
      match_sequence_files((dir / "pred").string(), (dir / "gt").string());
  const SequenceFiles& sequence = files.front();
  SequenceEvaluator stored("stored", {}), nudged("nudged", {});
  for (std::size_t i = 0; i < sequence.predictions.size(); ++i) {
    const cv::Mat prediction = read_pfm(sequence.predictions[i]);
    const cv::Mat truth = read_pfm(sequence.ground_truths[i]);
    cv::Mat moved = truth.clone();
    for (float& g : cv::Mat_<float>(moved)) g = std::nextafter(g, i % 2 ? 1e9f : -1e9f);
    stored.add(prediction, truth);
    nudged.add(prediction, moved);
  }
  const MetricValues a = stored.result().values, b = nudged.result().values;
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    const double change = relative_error(metric_value(b, key), metric_value(a, key));
    if (std::string(metric_keys()[key]) == "TEPE_r") {
      EXPECT_GT(change, 1e-5);
    } else {
      EXPECT_LT(change, 1e-6) << metric_keys()[key];
    }
  }
}

}  // namespace
}  // namespace tistsl::stages
