// The DynamicStereo variant on a hand-computed two-frame sequence.
#include "stages/eval/dynamic_stereo_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "stages/eval/folder_evaluation.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

cv::Mat row_of(std::initializer_list<float> values) {
  cv::Mat map(1, static_cast<int>(values.size()), CV_32FC1);
  std::copy(values.begin(), values.end(), map.begin<float>());
  return map;
}

TEST(DynamicStereoMetrics, PoolPixelsAndDropZeroErrorsFromTheDenominator) {
  DynamicStereoAccumulator accumulator;
  // Frame 0: g = 10 (e = 1), 0 (unknown), 20 (e = 0). Frame 1: 12 and 10 exact, 600 unknown.
  accumulator.add(row_of({11, 5, 20}), row_of({10, 0, 20}));
  accumulator.add(row_of({12, 10, 7}), row_of({12, 10, 600}));
  const MetricValues values = accumulator.values();
  EXPECT_DOUBLE_EQ(values.epe_px, 1.0);  // sum 1 over the one non-zero error, not over 4 pixels
  EXPECT_DOUBLE_EQ(values.bad3_pct, 0.0);
  // Pixel-aligned pair: only pixel 0 is valid in both; e = |(11 - 12) - (10 - 12)| = 1.
  EXPECT_DOUBLE_EQ(values.tepe_px, 1.0);
  EXPECT_DOUBLE_EQ(values.tepe_bad3_pct, 0.0);
  EXPECT_DOUBLE_EQ(values.tepe_r, 1.0 / (2.0 + 1e-3));
  EXPECT_DOUBLE_EQ(values.tepe_r_bad100_pct, 0.0);
  ASSERT_EQ(accumulator.frame_errors().size(), 2u);
  EXPECT_EQ(accumulator.frame_errors()[1].pixels, 0u);  // no non-zero error: scores 0
  EXPECT_DOUBLE_EQ(accumulator.frame_errors()[1].epe_px, 0.0);
  ASSERT_EQ(accumulator.pair_errors().size(), 1u);
}

TEST(DynamicStereoMetrics, TakeTheMagnitudeOfTheGroundTruth) {
  DynamicStereoAccumulator accumulator;
  accumulator.add(row_of({5, 9}), row_of({-5, -513}));  // |g| = 5 valid, 513 beyond 512
  EXPECT_DOUBLE_EQ(accumulator.values().epe_px, 0.0);
  EXPECT_TRUE(std::isnan(accumulator.values().tepe_px));  // one frame: no pair
}

TEST(DynamicStereoMetrics, SummaryIsLengthWeighted) {
  MetricValues short_sequence, long_sequence;
  short_sequence.epe_px = 1.0;
  long_sequence.epe_px = 4.0;
  long_sequence.tepe_px = 2.0;  // undefined in the short one: weighted over the long one only
  const MetricValues mean = length_weighted_mean({short_sequence, long_sequence}, {2, 4});
  EXPECT_DOUBLE_EQ(mean.epe_px, (1.0 * 2 + 4.0 * 4) / 6.0);
  EXPECT_DOUBLE_EQ(mean.tepe_px, 2.0);
  EXPECT_TRUE(std::isnan(mean.bad3_pct));
  EXPECT_THROW(length_weighted_mean({short_sequence}, {1, 2}), std::invalid_argument);
}

TEST(DynamicStereoMetrics, RejectBadFrames) {
  DynamicStereoAccumulator accumulator;
  EXPECT_THROW(accumulator.add(row_of({1, 2}), row_of({1, 2, 3})), std::invalid_argument);
  EXPECT_THROW(accumulator.add(row_of({NAN}), row_of({3})), std::invalid_argument);
  accumulator.add(row_of({1, 2}), row_of({1, 2}));
  EXPECT_THROW(accumulator.add(row_of({1, 2, 3}), row_of({1, 2, 3})), std::invalid_argument);
}

// Summaries of the metrics fixtures under `--protocol dynamicstereo`, computed with PyTorch 1.13
// (float32) by a line-by-line transcription of facebookresearch/dynamic_stereo's
// eval_endpoint_error_sequence (with the earlier revision's temp_epe_r), its evaluator's
// prediction masking and aggregate_eval_results' length weighting.
TEST(DynamicStereoMetrics, MatchTheReferenceCodeOnTheFixtures) {
  TISTSL_REQUIRE_SHARED(shared);
  const std::vector<std::pair<std::string, MetricValues>> cases = {
      {"case0", {1.525398089, 7.950485727, 2.3209917, 21.64701212, 6.550685516, 54.34086048}},
      {"case3", {1.534997463, 8.114587516, 2.323726416, 20.8452791, 5.699005663, 49.91361499}}};
  EvaluationOptions options;
  options.protocol = EvalProtocol::kDynamicStereo;
  for (const auto& [name, expected] : cases) {
    const std::string dir = shared + "/fixtures/metrics/" + name;
    if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
    const EvaluationResult result =
        evaluate_sequence_files(match_sequence_files(dir + "/pred", dir + "/gt"), options);
    for (std::size_t key = 0; key < metric_keys().size(); ++key) {
      const double want = metric_value(expected, key);
      EXPECT_NEAR(metric_value(result.summary, key), want, 1e-6 * want)
          << name << " " << metric_keys()[key];
    }
  }
}

}  // namespace
}  // namespace tistsl::stages
