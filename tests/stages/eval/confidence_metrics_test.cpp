// AUROC (exact and from histograms) and the confidence accumulator over valid pixels.
#include "stages/eval/confidence_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace tistsl::stages {
namespace {

// One row of pixels: ground truth 10 px everywhere, prediction 10 + error, confidence W.
struct Row {
  cv::Mat prediction, truth, confidence;
};

Row row(const std::vector<float>& errors, const std::vector<float>& weights) {
  const int n = static_cast<int>(errors.size());
  Row r{cv::Mat(1, n, CV_32FC1), cv::Mat(1, n, CV_32FC1, cv::Scalar(10)), cv::Mat(1, n, CV_32FC1)};
  for (int x = 0; x < n; ++x) {
    r.prediction.at<float>(0, x) = 10.0f + errors[x];
    r.confidence.at<float>(0, x) = weights[x];
  }
  return r;
}

TEST(Auroc, CountsTiesAsOneHalf) {
  // Positives score {0.4, 0.8}, negatives {0.1, 0.4, 0.4, 0.9}. Sorted: 0.1 (rank 1), the three
  // 0.4 (ranks 2, 3, 4, average 3), 0.8 (rank 5), 0.9 (rank 6). Positive rank sum R = 3 + 5 = 8,
  // U = R - P (P + 1) / 2 = 8 - 3 = 5; pair by pair: 0.4 beats 0.1 and ties the two 0.4 (2),
  // 0.8 beats 0.1, 0.4, 0.4 (3). AUROC = U / (P N) = 5 / (2 * 4) = 0.625.
  const std::vector<double> scores = {0.4, 0.1, 0.4, 0.9, 0.8, 0.4};
  const std::vector<bool> positives = {true, false, false, false, true, false};
  EXPECT_DOUBLE_EQ(auroc(scores, positives), 0.625);
}

TEST(Auroc, PerfectInvertedAndConstantScores) {
  const std::vector<bool> positives = {false, true, false, true, true};
  EXPECT_DOUBLE_EQ(auroc({0.1, 0.9, 0.2, 0.7, 0.8}, positives), 1.0);
  EXPECT_DOUBLE_EQ(auroc({0.9, 0.1, 0.8, 0.2, 0.3}, positives), 0.0);
  EXPECT_DOUBLE_EQ(auroc({0.3, 0.3, 0.3, 0.3, 0.3}, positives), 0.5);
}

TEST(Auroc, IsUndefinedWithoutBothClasses) {
  EXPECT_TRUE(std::isnan(auroc({0.1, 0.2}, {false, false})));
  EXPECT_TRUE(std::isnan(auroc({0.1, 0.2}, {true, true})));
  EXPECT_TRUE(std::isnan(auroc({}, {})));
}

TEST(Auroc, RejectsBadArguments) {
  EXPECT_THROW(auroc({0.1, 0.2}, {true}), std::invalid_argument);
  EXPECT_THROW(auroc({0.1, std::nan("")}, {true, false}), std::invalid_argument);
  EXPECT_THROW(auroc_of_histograms({1, 2}, {1}), std::invalid_argument);
}

TEST(AurocOfHistograms, MatchesTheExactValue) {
  // Bins 0, 1, 2 in ascending score: the case of CountsTiesAsOneHalf with 0.1 -> 0, 0.4 -> 1,
  // 0.8 and 0.9 -> 2, so those two now tie: U = 2 (as before) + (3 + 0.5) = 5.5.
  EXPECT_DOUBLE_EQ(auroc_of_histograms({0, 1, 1}, {1, 2, 1}), 5.5 / 8.0);
}

TEST(ConfidenceAccumulator, ScoresLowConfidenceAgainstErrorsAboveOnePixel) {
  ConfidenceAccumulator accumulator;
  // Errors 0, 2, 0.5, 3 px: positives are pixels 1 and 3. W: 0.9, 0.2, 0.6, 0.6 -> scores 1 - W
  // 0.1, 0.8, 0.4, 0.4: positive 0.8 beats both negatives (2), positive 0.4 beats 0.1 and ties
  // 0.4 (1.5); AUROC = 3.5 / 4.
  const Row r = row({0.0f, 2.0f, 0.5f, 3.0f}, {0.9f, 0.2f, 0.6f, 0.6f});
  accumulator.add(r.prediction, r.truth, r.confidence);
  const ConfidenceValues values = accumulator.values();
  EXPECT_EQ(values.pixels, 4u);
  EXPECT_DOUBLE_EQ(values.auroc, 3.5 / 4.0);
  EXPECT_NEAR(values.mean, (0.9 + 0.2 + 0.6 + 0.6) / 4.0, 1e-7);
  EXPECT_DOUBLE_EQ(values.low_pct, 25.0);
  EXPECT_DOUBLE_EQ(values.error_pct, 50.0);
}

TEST(ConfidenceAccumulator, CountsOnlyValidGroundTruthAndPoolsFrames) {
  ConfidenceAccumulator accumulator;
  Row first = row({5.0f, 5.0f, 5.0f, 0.0f}, {0.0f, 0.0f, 2.0f, 1.0f});
  first.truth.at<float>(0, 0) = 0.0f;           // unknown
  first.truth.at<float>(0, 1) = std::nanf("");  // unknown
  first.truth.at<float>(0, 2) = 300.0f;         // above CODD's 210 px: W = 2 is never read
  accumulator.add(first.prediction, first.truth, first.confidence);
  const Row second = row({4.0f}, {0.0f});  // frames may differ in size
  accumulator.add(second.prediction, second.truth, second.confidence);
  const ConfidenceValues values = accumulator.values();
  EXPECT_EQ(values.pixels, 2u);
  EXPECT_DOUBLE_EQ(values.auroc, 1.0);
  EXPECT_DOUBLE_EQ(values.mean, 0.5);
  EXPECT_DOUBLE_EQ(values.error_pct, 50.0);
}

TEST(ConfidenceAccumulator, IsUndefinedWithoutValidPixelsOrPositives) {
  ConfidenceAccumulator accumulator;
  EXPECT_TRUE(std::isnan(accumulator.values().auroc));
  EXPECT_TRUE(std::isnan(accumulator.values().mean));
  const Row exact = row({0.0f, 0.5f}, {0.3f, 0.8f});
  accumulator.add(exact.prediction, exact.truth, exact.confidence);
  EXPECT_TRUE(std::isnan(accumulator.values().auroc));
  EXPECT_DOUBLE_EQ(accumulator.values().error_pct, 0.0);
  EXPECT_NEAR(accumulator.values().mean, 0.55, 1e-7);
}

TEST(ConfidenceAccumulator, QuantisesIntegerLevelsExactly) {
  // W from 8- and 16-bit PNGs, with ties and near-ties: the 65536-level histogram must give the
  // exact AUROC of the same scores.
  cv::RNG rng(3);
  for (const double levels : {255.0, 65535.0}) {
    ConfidenceAccumulator accumulator;
    std::vector<double> scores;
    std::vector<bool> positives;
    Row r = row(std::vector<float>(4000, 0.0f), std::vector<float>(4000, 0.0f));
    for (int x = 0; x < r.truth.cols; ++x) {
      const bool bad = rng.uniform(0.0, 1.0) < 0.3;
      const int v = bad ? rng.uniform(0, 200) : rng.uniform(40, 256);  // overlapping classes
      // 16-bit: spread over the range, with neighbours one level apart.
      const int stored = levels == 255.0 ? v : v * 200 + rng.uniform(0, 2);
      const float w = static_cast<float>(stored / levels);
      r.prediction.at<float>(0, x) = bad ? 12.0f : 10.5f;
      r.confidence.at<float>(0, x) = w;
      scores.push_back(1.0 - w);
      positives.push_back(bad);
    }
    accumulator.add(r.prediction, r.truth, r.confidence);
    EXPECT_NEAR(accumulator.values().auroc, auroc(scores, positives), 1e-12) << levels;
  }
}

TEST(ConfidenceAccumulator, StreamsMillionsOfPixels) {
  // Four 1280x720 frames (3.7 M pixels): W = 0 exactly where the error is 2 px.
  ConfidenceAccumulator accumulator;
  const cv::Mat truth(720, 1280, CV_32FC1, cv::Scalar(50));
  for (int t = 0; t < 4; ++t) {
    cv::Mat prediction = truth.clone(), confidence(truth.size(), CV_32FC1, cv::Scalar(1));
    for (int y = t; y < truth.rows; y += 7) {
      prediction.row(y).setTo(52.0f);
      confidence.row(y).setTo(0.0f);
    }
    accumulator.add(prediction, truth, confidence);
  }
  const ConfidenceValues values = accumulator.values();
  EXPECT_EQ(values.pixels, 4u * 720u * 1280u);
  EXPECT_DOUBLE_EQ(values.auroc, 1.0);
  EXPECT_DOUBLE_EQ(values.low_pct, values.error_pct);
}

TEST(ConfidenceAccumulator, RejectsBadFrames) {
  ConfidenceAccumulator accumulator;
  const Row r = row({0.0f, 0.0f}, {0.5f, 0.5f});
  EXPECT_THROW(accumulator.add(r.prediction, r.truth, cv::Mat(1, 3, CV_32FC1)),
               std::invalid_argument);
  EXPECT_THROW(accumulator.add(r.prediction, r.truth, cv::Mat(1, 2, CV_8UC1)),
               std::invalid_argument);
  EXPECT_THROW(accumulator.add(cv::Mat(), r.truth, r.confidence), std::invalid_argument);
  Row out_of_range{r.prediction, r.truth, r.confidence.clone()};
  out_of_range.confidence.at<float>(0, 1) = 1.5f;  // pixel 0 is fine: the frame adds nothing
  try {
    accumulator.add(out_of_range.prediction, out_of_range.truth, out_of_range.confidence);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()),
              "confidence must be finite and within [0, 1], got 1.500000 at (1, 0)");
  }
  Row not_finite{r.prediction.clone(), r.truth, r.confidence};
  not_finite.prediction.at<float>(0, 1) = INFINITY;
  EXPECT_THROW(accumulator.add(not_finite.prediction, not_finite.truth, not_finite.confidence),
               std::invalid_argument);
  EXPECT_EQ(accumulator.values().pixels, 0u);
}

TEST(ConfidenceKeys, NameTheValuesInOrder) {
  ConfidenceValues values;
  values.auroc = 1;
  values.mean = 2;
  values.low_pct = 3;
  values.error_pct = 4;
  ASSERT_EQ(confidence_keys().size(), 4u);
  EXPECT_STREQ(confidence_keys()[0], "confidence_auroc");
  EXPECT_STREQ(confidence_keys()[3], "error_gt1px_pct");
  for (std::size_t key = 0; key < 4; ++key) EXPECT_EQ(confidence_value(values, key), key + 1.0);
  EXPECT_THROW(confidence_value(values, 4), std::out_of_range);
}

}  // namespace
}  // namespace tistsl::stages
