// CODD per-frame and temporal errors on small hand-computed maps.
#include "stages/eval/disparity_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tistsl::stages {
namespace {

cv::Mat map_of(int rows, int cols, std::initializer_list<float> values) {
  cv::Mat map(rows, cols, CV_32FC1);
  std::copy(values.begin(), values.end(), map.begin<float>());
  return map;
}

cv::Mat uniform_flow(cv::Size size, float u, float v) {
  return cv::Mat(size, CV_32FC2, cv::Scalar(u, v));
}

TEST(CoddFrameErrors, AverageOnlyPixelsWithValidGroundTruth) {
  // g = 0 (unknown), 1 (not > 1), 250 (not < 210) and NaN are left out; 4 valid pixels remain.
  const cv::Mat gt = map_of(2, 4, {10, 0, 1, 20, 250, 30, NAN, 5});
  const cv::Mat pred = map_of(2, 4, {11, 99, 99, 24, 0, 30, 7, 5});
  const FrameErrors errors = codd_frame_errors(pred, gt);
  EXPECT_EQ(errors.pixels, 4u);  // g = 10, 20, 30, 5
  EXPECT_DOUBLE_EQ(errors.epe_px, (1.0 + 4.0 + 0.0 + 0.0) / 4.0);
  EXPECT_DOUBLE_EQ(errors.bad3_pct, 25.0);  // only |24 - 20| > 3
}

TEST(CoddFrameErrors, FrameWithoutValidPixelIsUndefined) {
  const FrameErrors errors = codd_frame_errors(map_of(1, 2, {5, 5}), map_of(1, 2, {0, 300}));
  EXPECT_EQ(errors.pixels, 0u);
  EXPECT_TRUE(std::isnan(errors.epe_px));
  EXPECT_TRUE(std::isnan(errors.bad3_pct));
}

TEST(CoddFrameErrors, RejectsBadInputs) {
  const cv::Mat gt = map_of(1, 2, {5, 5});
  EXPECT_THROW(codd_frame_errors(map_of(2, 1, {5, 5}), gt), std::invalid_argument);
  EXPECT_THROW(codd_frame_errors(cv::Mat(1, 2, CV_64FC1, cv::Scalar(5)), gt),
               std::invalid_argument);
  try {
    codd_frame_errors(map_of(1, 2, {5, INFINITY}), gt);
    FAIL() << "a non-finite prediction at a valid pixel must be rejected";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("(1, 0)"), std::string::npos) << error.what();
  }
  // Where the ground truth is unknown the prediction is not looked at.
  EXPECT_NO_THROW(codd_frame_errors(map_of(1, 2, {5, NAN}), map_of(1, 2, {5, 0})));
}

TEST(CoddPairErrors, ZeroFlowComparesChangesPixelByPixel) {
  const cv::Mat g0 = map_of(1, 3, {10, 10, 10});
  const cv::Mat g1 = map_of(1, 3, {12, 10, 10.5f});
  const cv::Mat d0 = map_of(1, 3, {10, 10, 10});
  const cv::Mat d1 = map_of(1, 3, {12, 15, 10});
  // e = |(d1 - d0) - (g1 - g0)| = 0, 5, 0.5; ratio = e / (|g1 - g0| + 1e-3).
  const PairErrors errors = codd_pair_errors(d0, g0, d1, g1, cv::Mat());
  EXPECT_EQ(errors.pixels, 3u);
  EXPECT_NEAR(errors.tepe_px, 5.5 / 3.0, 1e-12);
  EXPECT_NEAR(errors.tepe_bad3_pct, 100.0 / 3.0, 1e-12);
  EXPECT_NEAR(errors.tepe_r, (0.0 + 5.0 / 0.001 + 0.5 / 0.501) / 3.0, 1e-9);
  EXPECT_NEAR(errors.tepe_r_bad100_pct, 100.0 / 3.0, 1e-12);
}

TEST(CoddPairErrors, WarpsTheCurrentFrameToThePreviousByNearestPixel) {
  // Flow u = 0.6 rounds to +1: pixel x of frame t-1 is compared with pixel x + 1 of frame t.
  const cv::Mat g0 = map_of(1, 3, {10, 20, 30});
  const cv::Mat g1 = map_of(1, 3, {99, 10, 20});  // the scene moved right by one pixel
  const cv::Mat d0 = map_of(1, 3, {10, 20, 30});
  const cv::Mat d1 = map_of(1, 3, {50, 14, 20});
  const PairErrors errors = codd_pair_errors(d0, g0, d1, g1, uniform_flow({3, 1}, 0.6f, 0.0f));
  // x = 2 leaves the image after the flow; x = 0, 1 see e = |4 - 0| and |0 - 0|.
  EXPECT_EQ(errors.pixels, 2u);
  EXPECT_DOUBLE_EQ(errors.tepe_px, 2.0);
  EXPECT_DOUBLE_EQ(errors.tepe_bad3_pct, 50.0);
}

TEST(CoddPairErrors, MaskNeedsValidityAtBothPositionsOfFrameT) {
  const cv::Mat g0 = map_of(1, 3, {10, 10, 10});
  const cv::Mat d = map_of(1, 3, {10, 10, 10});
  const cv::Mat flow = uniform_flow({3, 1}, 1.0f, 0.0f);
  // x = 0 warps to x = 1 (valid) but g_t(0) is unknown: left out. x = 1 warps to the unknown x = 2.
  const PairErrors errors = codd_pair_errors(d, g0, d, map_of(1, 3, {0, 10, 0}), flow);
  EXPECT_EQ(errors.pixels, 0u);
  EXPECT_TRUE(std::isnan(errors.tepe_px));
}

TEST(CoddPairErrors, LeavesOutLargeFlow) {
  const cv::Mat g = cv::Mat(1, 400, CV_32FC1, cv::Scalar(50));
  cv::Mat flow = uniform_flow(g.size(), 0.0f, 0.0f);
  flow.at<cv::Vec2f>(0, 0) = cv::Vec2f(210.0f, 0.0f);   // magnitude 210: left out
  flow.at<cv::Vec2f>(0, 1) = cv::Vec2f(209.0f, 10.0f);  // magnitude > 210: left out (y leaves, too)
  flow.at<cv::Vec2f>(0, 2) = cv::Vec2f(209.0f, 0.0f);   // kept
  const PairErrors errors = codd_pair_errors(g, g, g, g, flow);
  EXPECT_EQ(errors.pixels, 398u);
}

TEST(CoddPairErrors, RejectsBadInputs) {
  const cv::Mat g = map_of(1, 2, {5, 5});
  EXPECT_THROW(codd_pair_errors(g, g, g, map_of(2, 1, {5, 5}), cv::Mat()), std::invalid_argument);
  EXPECT_THROW(codd_pair_errors(g, g, g, g, cv::Mat(1, 2, CV_32FC1, cv::Scalar(0))),
               std::invalid_argument);
  EXPECT_THROW(codd_pair_errors(g, g, g, g, uniform_flow({3, 1}, 0, 0)), std::invalid_argument);
  EXPECT_THROW(codd_pair_errors(map_of(1, 2, {NAN, 5}), g, g, g, cv::Mat()), std::invalid_argument);
}

TEST(WarpNearest, RoundsHalvesToEvenAndZeroesOutside) {
  const cv::Mat image = map_of(1, 4, {1, 2, 3, 4});
  const cv::Mat warped = warp_nearest(image, uniform_flow(image.size(), 0.5f, 0.0f));
  // x + 0.5 = 0.5, 1.5, 2.5, 3.5 -> 0, 2, 2, 4 (outside).
  EXPECT_FLOAT_EQ(warped.at<float>(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(warped.at<float>(0, 1), 3.0f);
  EXPECT_FLOAT_EQ(warped.at<float>(0, 2), 3.0f);
  EXPECT_FLOAT_EQ(warped.at<float>(0, 3), 0.0f);
  EXPECT_THROW(warp_nearest(image, cv::Mat()), std::invalid_argument);
}

TEST(MetricValues, KeysMatchTheFields) {
  MetricValues values;
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    metric_value(values, key) = static_cast<double>(key);
  }
  EXPECT_EQ(values.epe_px, 0.0);
  EXPECT_EQ(values.tepe_r_bad100_pct, 5.0);
  EXPECT_STREQ(metric_keys()[4], "TEPE_r");
  EXPECT_THROW(metric_value(values, 6), std::out_of_range);
}

}  // namespace
}  // namespace tistsl::stages
