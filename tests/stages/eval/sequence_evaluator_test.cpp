// Sequences and summaries under both protocols, with and without depth and confidence.
#include "stages/eval/sequence_evaluator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tistsl::stages {
namespace {

cv::Mat filled(float value, cv::Size size = {4, 3}) {
  return cv::Mat(size, CV_32FC1, cv::Scalar(value));
}

TEST(SequenceEvaluator, CoddAveragesFramesThenPairsSkippingEmptyOnes) {
  SequenceEvaluator evaluator("s", {});
  evaluator.add(filled(12), filled(10));  // EPE 2
  evaluator.add(filled(5), filled(0));    // no valid ground truth: skipped, pair (0, 1) empty
  evaluator.add(filled(24), filled(20));  // EPE 4; pair (1, 2) empty (frame 1 unknown)
  evaluator.add(filled(24), filled(21));  // EPE 3; pair (2, 3): e = |0 - 1| = 1
  const SequenceMetrics metrics = evaluator.result();
  EXPECT_EQ(metrics.frame_count, 4u);
  EXPECT_DOUBLE_EQ(metrics.values.epe_px, 3.0);
  EXPECT_DOUBLE_EQ(metrics.values.bad3_pct, 100.0 / 3.0);  // only frame 2 has errors > 3
  ASSERT_EQ(metrics.pairs.size(), 3u);
  EXPECT_EQ(metrics.pairs[0].pixels, 0u);
  EXPECT_EQ(metrics.pairs[1].pixels, 0u);
  EXPECT_DOUBLE_EQ(metrics.values.tepe_px, 1.0);
  EXPECT_NEAR(metrics.values.tepe_r, 1.0 / 1.001, 1e-12);
}

TEST(SequenceEvaluator, TheFlowGivenWithAFrameWarpsTheNextOne) {
  cv::Mat g0 = (cv::Mat_<float>(1, 3) << 10, 20, 30);
  cv::Mat g1 = (cv::Mat_<float>(1, 3) << 50, 10, 20);  // moved right by one pixel
  const cv::Mat right(g0.size(), CV_32FC2, cv::Scalar(1, 0));
  SequenceEvaluator with_flow("a", {}), without_flow("b", {});
  with_flow.add(g0, g0, right);
  with_flow.add(g1, g1, cv::Mat());
  without_flow.add(g0, g0);
  without_flow.add(g1, g1, right);  // the last frame's flow is not used
  // A perfect prediction has zero temporal error whatever the motion.
  EXPECT_DOUBLE_EQ(with_flow.result().values.tepe_px, 0.0);
  EXPECT_EQ(with_flow.result().pairs[0].pixels, 2u);
  EXPECT_EQ(without_flow.result().pairs[0].pixels, 3u);
}

TEST(SequenceEvaluator, DepthMaeAveragesFramesWithCoverage) {
  EvaluationOptions options;
  options.depth = DepthOptions{100.0, 5.0};
  SequenceEvaluator evaluator("s", options);
  evaluator.add(filled(10), filled(12.5f));  // 50 mm vs 40 mm
  evaluator.add(filled(10), filled(0));      // no ground truth: skipped
  const SequenceMetrics metrics = evaluator.result();
  ASSERT_EQ(metrics.depth_frames.size(), 2u);
  EXPECT_TRUE(std::isnan(metrics.depth_frames[1].mae));
  EXPECT_NEAR(metrics.depth_mae_mm, 10.0, 1e-4);
}

TEST(SequenceEvaluator, RejectsFramesOfAnotherSizeAndEmptyResults) {
  SequenceEvaluator evaluator("s", {});
  EXPECT_THROW(evaluator.result(), std::logic_error);
  evaluator.add(filled(1), filled(1));
  EXPECT_THROW(evaluator.add(filled(1, {5, 3}), filled(1, {5, 3})), std::invalid_argument);
}

TEST(Summarize, CoddIsUnweightedAndDynamicStereoLengthWeighted) {
  SequenceMetrics a, b;
  a.frame_count = 1;
  a.values.epe_px = 1.0;
  a.depth_mae_mm = 2.0;
  b.frame_count = 3;
  b.values.epe_px = 5.0;
  const EvaluationResult codd = summarize({a, b}, EvalProtocol::kCodd, true);
  EXPECT_DOUBLE_EQ(codd.summary.epe_px, 3.0);
  EXPECT_TRUE(std::isnan(codd.summary.tepe_px));
  EXPECT_DOUBLE_EQ(codd.depth_mae_mm, 2.0);
  const EvaluationResult dynamic = summarize({a, b}, EvalProtocol::kDynamicStereo, false);
  EXPECT_DOUBLE_EQ(dynamic.summary.epe_px, (1.0 + 15.0) / 4.0);
}

TEST(SequenceEvaluator, ConfidencePoolsThePixelsOfAllFrames) {
  EvaluationOptions options;
  options.confidence = ConfidenceOptions{};
  SequenceEvaluator evaluator("s", options);
  evaluator.add(filled(13), filled(10), cv::Mat(), filled(0.25f));  // every pixel bad, W low
  evaluator.add(filled(10), filled(10), cv::Mat(), filled(0.75f));  // every pixel good, W high
  const SequenceMetrics metrics = evaluator.result();
  EXPECT_EQ(metrics.confidence.pixels, 24u);
  EXPECT_DOUBLE_EQ(metrics.confidence.auroc, 1.0);  // per frame it would be undefined
  EXPECT_DOUBLE_EQ(metrics.confidence.mean, 0.5);
  EXPECT_DOUBLE_EQ(metrics.confidence.low_pct, 50.0);
  EXPECT_DOUBLE_EQ(metrics.confidence.error_pct, 50.0);
}

TEST(SequenceEvaluator, ConfidenceMapsComeWithEveryFrameOrNone) {
  EvaluationOptions options;
  options.confidence = ConfidenceOptions{};
  SequenceEvaluator with("s", options), without("t", {});
  try {
    with.add(filled(10), filled(10));
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()), "sequence 's': frame 0 has no confidence map");
  }
  EXPECT_THROW(without.add(filled(10), filled(10), cv::Mat(), filled(0.5f)), std::invalid_argument);
  EXPECT_EQ(with.frames(), 0u);  // the rejected frame is not counted
}

TEST(Summarize, ConfidenceIsUnweightedUnderBothProtocols) {
  SequenceMetrics a, b, c;
  a.frame_count = 1;
  a.confidence.auroc = 0.9;
  a.confidence.mean = 0.2;
  b.frame_count = 3;
  b.confidence.auroc = 0.5;
  b.confidence.mean = 0.6;
  c.frame_count = 2;  // no positives: AUROC undefined, left out
  c.confidence.mean = 0.7;
  for (const EvalProtocol protocol : {EvalProtocol::kCodd, EvalProtocol::kDynamicStereo}) {
    const EvaluationResult result = summarize({a, b, c}, protocol, false, true);
    EXPECT_TRUE(result.has_confidence);
    EXPECT_DOUBLE_EQ(result.confidence.auroc, 0.7);
    EXPECT_DOUBLE_EQ(result.confidence.mean, 0.5);
  }
  EXPECT_FALSE(summarize({a}, EvalProtocol::kCodd, false).has_confidence);
}

TEST(EvalProtocol, ParsesTheTwoNames) {
  EXPECT_EQ(parse_eval_protocol("codd"), EvalProtocol::kCodd);
  EXPECT_EQ(parse_eval_protocol("dynamicstereo"), EvalProtocol::kDynamicStereo);
  EXPECT_EQ(protocol_name(EvalProtocol::kDynamicStereo), "dynamicstereo");
  EXPECT_THROW(parse_eval_protocol("kitti"), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
