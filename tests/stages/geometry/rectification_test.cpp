#include "stages/geometry/rectification.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/geometry/vertical_disparity.h"
#include "tests/stages/video/synthetic_rig.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::make_rig;
using tistsl::testing::render_view;
using tistsl::testing::SyntheticRig;

template <typename Call>
std::string error_of(Call&& call) {
  try {
    call();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

double mean_abs_dy(const FeatureMatches& matches) {
  double sum = 0.0;
  for (std::size_t i = 0; i < matches.left.size(); ++i) {
    sum += std::abs(matches.left[i].y - matches.right[i].y);
  }
  return matches.left.empty() ? 1e9 : sum / static_cast<double>(matches.left.size());
}

double median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// Mean |left(x, y) - right(x - d, y)| over pixels that are inside both images and not black
// (outside the rectified view) in either.
double warp_error(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disparity) {
  cv::Mat map_x(disparity.size(), CV_32FC1), map_y(disparity.size(), CV_32FC1);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      map_x.at<float>(y, x) = static_cast<float>(x) - disparity.at<float>(y, x);
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  }
  cv::Mat warped, grey_left, grey_warped;
  cv::remap(right, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::cvtColor(left, grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(warped, grey_warped, cv::COLOR_BGR2GRAY);
  double sum = 0.0;
  int count = 0;
  for (int y = 8; y < disparity.rows - 8; ++y) {
    for (int x = 8; x < disparity.cols - 8; ++x) {
      const int a = grey_left.at<uchar>(y, x), b = grey_warped.at<uchar>(y, x);
      if (a == 0 || b == 0) continue;
      sum += std::abs(a - b);
      ++count;
    }
  }
  return count > 0 ? sum / count : 1e9;
}

TEST(Rectifier, RoundTripAlignsRowsAndRecoversDisparity) {
  const SyntheticRig rig = make_rig();
  const cv::Mat raw_left = render_view(rig, 1), raw_right = render_view(rig, 2);
  const FeatureMatches before = match_features(raw_left, raw_right);
  ASSERT_GE(before.left.size(), 50u);
  EXPECT_GT(mean_abs_dy(before), 3.0);

  const Rectifier rectifier(rig.calibration, rig.size);
  cv::Mat left, right;
  rectifier.rectify(raw_left, raw_right, left, right);
  const FeatureMatches after = match_features(left, right);
  ASSERT_GE(after.left.size(), 50u);
  EXPECT_LT(mean_abs_dy(after), 0.5);

  const cv::Mat truth = testing::disparity_after(rig, rectifier);
  std::vector<double> residual, signed_residual;
  for (std::size_t i = 0; i < after.left.size(); ++i) {
    const double d = truth.at<float>(cvRound(after.left[i].y), cvRound(after.left[i].x));
    residual.push_back(std::abs(after.left[i].x - after.right[i].x - d));
    signed_residual.push_back(after.left[i].x - after.right[i].x - d);
  }
  EXPECT_LT(median(residual), 0.5);
  EXPECT_LT(std::abs(median(signed_residual)), 0.1);  // feature noise, but no bias
  const double zero = warp_error(left, right, cv::Mat::zeros(truth.size(), CV_32FC1));
  const double warped = warp_error(left, right, truth);
  EXPECT_LT(warped * 3.0, zero) << "warped " << warped << " zero " << zero;
  EXPECT_LT(warped, 8.0);
}

TEST(Rectifier, GeometryKeepsTheBaselineAndAlignsItWithX) {
  const SyntheticRig rig = make_rig();
  const Rectifier rectifier(rig.calibration, rig.size);
  const StereoGeometry geometry = rectifier.geometry();
  EXPECT_NEAR(geometry.baseline, rig.baseline, 1e-9);
  EXPECT_DOUBLE_EQ(geometry.focal_px, rectifier.P1().at<double>(0, 0));
  EXPECT_EQ(geometry.units, "mm");
  const StereoGeometry from_q = geometry_from_q(rectifier.Q());
  EXPECT_NEAR(from_q.focal_px, geometry.focal_px, 1e-9);
  EXPECT_NEAR(from_q.baseline, geometry.baseline, 1e-9);
  // The rectifier's frame differs from the rig's true one by a rotation about the baseline only.
  const cv::Matx33d R1(rectifier.R1());
  const cv::Vec3d baseline_dir = R1 * (rig.true_1.t() * cv::Vec3d(1, 0, 0));
  EXPECT_NEAR(baseline_dir[0], 1.0, 1e-9);
}

TEST(Rectifier, RectifiedCalibrationIsRectifiedAndKeepsTheGeometry) {
  const SyntheticRig rig = make_rig();
  const Rectifier rectifier(rig.calibration, rig.size);
  const StereoCalibration rectified = rectifier.rectified_calibration();
  EXPECT_TRUE(is_rectified(rectified));
  EXPECT_EQ(rectified.image_size, rig.size);
  const StereoGeometry geometry = rectified_geometry(rectified);
  EXPECT_NEAR(geometry.focal_px, rectifier.geometry().focal_px, 1e-9);
  EXPECT_NEAR(geometry.baseline, rig.baseline, 1e-9);
  EXPECT_LT(cv::norm(geometry.Q, rectifier.Q(), cv::NORM_INF), 1e-9);
}

TEST(Rectifier, ScalesIntrinsicsToTheFrameSize) {
  SyntheticRig rig = make_rig();
  const Rectifier full(rig.calibration, rig.size);
  const Rectifier half(rig.calibration, cv::Size(160, 120));
  // alpha = 0 crops to whole valid pixels, so the focal lengths agree to the pixel grid only.
  EXPECT_NEAR(half.geometry().focal_px, full.geometry().focal_px / 2.0,
              0.005 * full.geometry().focal_px);
  EXPECT_NEAR(half.geometry().baseline, rig.baseline, 1e-9);
  const std::string message = error_of([&] { Rectifier(rig.calibration, cv::Size(320, 180)); });
  EXPECT_NE(message.find("another aspect ratio"), std::string::npos) << message;
}

TEST(Rectifier, AlphaOneKeepsEveryPixel) {
  const SyntheticRig rig = make_rig();
  const Rectifier cropped(rig.calibration, rig.size, {0.0, true});
  const Rectifier all(rig.calibration, rig.size, {1.0, true});
  // Keeping every source pixel needs a wider field of view, i.e. a shorter focal length.
  EXPECT_LT(all.geometry().focal_px, cropped.geometry().focal_px);
}

TEST(Rectifier, RejectsBadArguments) {
  SyntheticRig rig = make_rig();
  rig.calibration.source = "rig.yaml";
  EXPECT_NE(error_of([&] {
              Rectifier(rig.calibration, rig.size, {2.0, true});
            }).find("alpha"),
            std::string::npos);
  EXPECT_NE(error_of([&] { Rectifier(rig.calibration, cv::Size()); }).find("rig.yaml"),
            std::string::npos);
  StereoCalibration swapped = rig.calibration;
  swapped.T = -swapped.T;
  const std::string message = error_of([&] { Rectifier(swapped, rig.size); });
  EXPECT_NE(message.find("rig.yaml"), std::string::npos) << message;
  EXPECT_NE(message.find("swap left and right"), std::string::npos) << message;
  StereoCalibration vertical = rig.calibration;
  vertical.T = (cv::Mat_<double>(3, 1) << 0.1, -5.0, 0.0);
  EXPECT_NE(error_of([&] { Rectifier(vertical, rig.size); }).find("vertical"), std::string::npos);
  StereoCalibration broken = rig.calibration;
  broken.K1 = cv::Mat::eye(2, 2, CV_64F);
  EXPECT_NE(error_of([&] { Rectifier(broken, rig.size); }).find("'K1' must be 3x3, got 2x2"),
            std::string::npos);
}

TEST(Rectifier, RejectsFramesOfAnotherSize) {
  const SyntheticRig rig = make_rig();
  const Rectifier rectifier(rig.calibration, rig.size);
  const cv::Mat small(100, 100, CV_8UC3, cv::Scalar::all(0));
  const cv::Mat good(rig.size, CV_8UC3, cv::Scalar::all(0));
  cv::Mat left, right;
  EXPECT_THROW(rectifier.rectify(small, good, left, right), std::invalid_argument);
  EXPECT_THROW(rectifier.rectify(good, small, left, right), std::invalid_argument);
}

TEST(Rectifier, RectifiedGeometryRequiresARectifiedCalibration) {
  const SyntheticRig rig = make_rig();
  EXPECT_THROW(rectified_geometry(rig.calibration), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
