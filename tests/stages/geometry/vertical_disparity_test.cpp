#include "stages/geometry/vertical_disparity.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "tests/stages/video/synthetic_rig.h"

namespace tistsl::stages {
namespace {

// `image` moved by (dx, dy) pixels: a pixel at x in the result came from x - dx.
cv::Mat shifted(const cv::Mat& image, double dx, double dy) {
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(image, out, M, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

cv::Mat texture() { return testing::random_texture(1024, 3)(cv::Rect(0, 0, 320, 240)).clone(); }

TEST(VerticalDisparity, HorizontalShiftHasNoVerticalDisparity) {
  const cv::Mat left = texture();
  const VerticalDisparity measured = measure_vertical_disparity(left, shifted(left, -7.0, 0.0));
  EXPECT_GE(measured.matches, 50u);
  EXPECT_LT(measured.median_abs_dy, 0.2);
  EXPECT_LT(measured.mean_abs_dy, 0.3);
  EXPECT_NEAR(measured.median_dx, 7.0, 0.3);
  EXPECT_EQ(vertical_disparity_warning(measured, "pair"), "");
}

TEST(VerticalDisparity, VerticalShiftIsMeasuredAndWarned) {
  const cv::Mat left = texture();
  const VerticalDisparity measured = measure_vertical_disparity(left, shifted(left, -5.0, 3.0));
  EXPECT_GE(measured.matches, 50u);
  EXPECT_NEAR(measured.median_abs_dy, 3.0, 0.3);
  const std::string warning = vertical_disparity_warning(measured, "frame 0 of 'dir'");
  EXPECT_NE(warning.find("frame 0 of 'dir' does not look rectified"), std::string::npos) << warning;
  EXPECT_EQ(warning.find('\n'), std::string::npos);
}

TEST(VerticalDisparity, GreyAndColourInputsAgree) {
  const cv::Mat left = texture();
  const cv::Mat right = shifted(left, -4.0, 1.5);
  cv::Mat grey_left, grey_right;
  cv::cvtColor(left, grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(right, grey_right, cv::COLOR_BGR2GRAY);
  const VerticalDisparity colour = measure_vertical_disparity(left, right);
  const VerticalDisparity grey = measure_vertical_disparity(grey_left, grey_right);
  EXPECT_EQ(colour.matches, grey.matches);
  EXPECT_DOUBLE_EQ(colour.median_abs_dy, grey.median_abs_dy);
}

TEST(VerticalDisparity, FeaturelessPairIsInconclusive) {
  const cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  const VerticalDisparity measured = measure_vertical_disparity(flat, flat);
  EXPECT_EQ(measured.matches, 0u);
  const std::string note = vertical_disparity_warning(measured, "flat");
  EXPECT_NE(note.find("too few feature matches"), std::string::npos) << note;
}

TEST(VerticalDisparity, RejectsEmptyAndNonByteImages) {
  const cv::Mat good = texture();
  EXPECT_THROW(measure_vertical_disparity(cv::Mat(), good), std::invalid_argument);
  EXPECT_THROW(measure_vertical_disparity(good, cv::Mat(10, 10, CV_32FC1, 0.0f)),
               std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
