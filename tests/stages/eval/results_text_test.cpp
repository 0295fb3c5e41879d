// JSON, CSV and table output of evaluation results.
#include "stages/eval/results_text.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

EvaluationResult two_sequences() {
  SequenceEvaluator a("alpha", {}), b("beta", {});
  const cv::Mat gt(2, 2, CV_32FC1, cv::Scalar(10));
  a.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(11)), gt);
  a.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(15)), gt);
  b.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(10.5)), gt);  // one frame: TEPE undefined
  return summarize({a.result(), b.result()}, EvalProtocol::kCodd, false);
}

TEST(MetricsJson, HoldsSummarySequencesAndPerFrameValues) {
  const nlohmann::json json = nlohmann::json::parse(metrics_json(two_sequences()));
  EXPECT_EQ(json.at("protocol"), "codd");
  ASSERT_EQ(json.at("summary").size(), 6u);
  EXPECT_DOUBLE_EQ(json.at("summary").at("EPE_px").get<double>(), (3.0 + 0.5) / 2.0);
  EXPECT_DOUBLE_EQ(json.at("summary").at("TEPE_px").get<double>(), 4.0);  // alpha only
  ASSERT_EQ(json.at("sequences").size(), 2u);
  EXPECT_EQ(json.at("sequences").at("alpha").size(), 6u);
  EXPECT_TRUE(json.at("sequences").at("beta").at("TEPE_px").is_null());
  EXPECT_EQ(json.at("per_frame").at("alpha").at("EPE_px").size(), 2u);
  EXPECT_EQ(json.at("per_frame").at("alpha").at("TEPE_px").size(), 1u);
  EXPECT_EQ(json.at("per_frame").at("alpha").at("frames"), 2);
  EXPECT_FALSE(json.contains("comparison"));
}

TEST(MetricsJson, KeepsFullPrecisionAndAddsComparisons) {
  EvaluationResult result = two_sequences();
  result.summary.epe_px = 1.0 / 3.0;
  const MethodComparison comparison =
      compare_methods(result, result, "A", "B", ComparisonUnit::kSequences);
  const nlohmann::json json = nlohmann::json::parse(metrics_json(result, &comparison));
  EXPECT_EQ(json.at("summary").at("EPE_px").get<double>(), 1.0 / 3.0);
  EXPECT_EQ(json.at("comparison").at("unit"), "sequences");
  EXPECT_EQ(json.at("comparison").at("EPE_px").at("pairs"), 2);
}

TEST(MetricsCsv, OneRowPerSequenceAndASummary) {
  const std::string csv = metrics_csv(two_sequences());
  std::istringstream lines(csv);
  std::string header, alpha, beta, summary;
  std::getline(lines, header);
  std::getline(lines, alpha);
  std::getline(lines, beta);
  std::getline(lines, summary);
  EXPECT_EQ(header,
            "sequence,frames,EPE_px,bad3_pct,TEPE_px,TEPE_bad3_pct,TEPE_r,TEPE_r_bad100_pct");
  EXPECT_EQ(alpha.rfind("alpha,2,3,50,4,100,", 0), 0u) << alpha;
  EXPECT_EQ(beta, "beta,1,0.5,0,,,,");
  EXPECT_EQ(summary.rfind("summary,3,1.75,25,4,", 0), 0u) << summary;
}

// alpha: AUROC 1 (its bad frame has the low W); beta: no pixel above 1 px, AUROC undefined.
EvaluationResult with_confidence() {
  EvaluationOptions options;
  options.confidence = ConfidenceOptions{};
  SequenceEvaluator a("alpha", options), b("beta", options);
  const cv::Mat gt(2, 2, CV_32FC1, cv::Scalar(10));
  a.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(10)), gt, cv::Mat(),
        cv::Mat(2, 2, CV_32FC1, cv::Scalar(1)));
  a.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(15)), gt, cv::Mat(),
        cv::Mat(2, 2, CV_32FC1, cv::Scalar(0)));
  b.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(10.5)), gt, cv::Mat(),
        cv::Mat(2, 2, CV_32FC1, cv::Scalar(0.25)));
  return summarize({a.result(), b.result()}, EvalProtocol::kCodd, false, true);
}

TEST(MetricsJson, AddsConfidenceKeysOnlyWhenEvaluated) {
  const nlohmann::json json = nlohmann::json::parse(metrics_json(with_confidence()));
  const nlohmann::json& alpha = json.at("sequences").at("alpha");
  EXPECT_EQ(alpha.size(), 10u);
  EXPECT_DOUBLE_EQ(alpha.at("confidence_auroc").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(alpha.at("confidence_mean").get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(alpha.at("confidence_low_pct").get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(alpha.at("error_gt1px_pct").get<double>(), 50.0);
  EXPECT_TRUE(json.at("sequences").at("beta").at("confidence_auroc").is_null());
  EXPECT_DOUBLE_EQ(json.at("summary").at("confidence_auroc").get<double>(), 1.0);  // alpha only
  EXPECT_DOUBLE_EQ(json.at("summary").at("confidence_mean").get<double>(), (0.5 + 0.25) / 2.0);
  const nlohmann::json plain = nlohmann::json::parse(metrics_json(two_sequences()));
  EXPECT_FALSE(plain.at("summary").contains("confidence_auroc"));
  EXPECT_FALSE(plain.at("sequences").at("alpha").contains("confidence_mean"));
}

TEST(MetricsCsv, AddsConfidenceColumnsOnlyWhenEvaluated) {
  const std::string csv = metrics_csv(with_confidence());
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "sequence,frames,EPE_px,bad3_pct,TEPE_px,TEPE_bad3_pct,TEPE_r,TEPE_r_bad100_pct,"
            "confidence_auroc,confidence_mean,confidence_low_pct,error_gt1px_pct");
  EXPECT_NE(csv.find("\nbeta,1,0.5,0,,,,,,0.25,100,0\n"), std::string::npos) << csv;
  EXPECT_EQ(metrics_csv(two_sequences()).find("confidence"), std::string::npos);
  const std::string table = metrics_table(with_confidence());
  EXPECT_NE(table.find("confidence_auroc"), std::string::npos);
  EXPECT_EQ(metrics_table(two_sequences()).find("confidence"), std::string::npos);
}

TEST(MetricsTable, NamesEverySequence) {
  const std::string table = metrics_table(two_sequences());
  EXPECT_NE(table.find("alpha"), std::string::npos);
  EXPECT_NE(table.find("summary"), std::string::npos);
  EXPECT_NE(table.find("1.7500"), std::string::npos);
}

TEST(WriteTextFile, WritesAtomicallyIntoNewFolders) {
  const std::string path = tistsl::testing::scratch_dir("results_text") + "/a/b/out.json";
  write_text_file(path, "JSON", "{}\n");
  std::ifstream in(path);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "{}\n");
  EXPECT_THROW(write_text_file("/proc/no/such/dir/x.json", "JSON", "{}"), std::runtime_error);
}

}  // namespace
}  // namespace tistsl::stages
