#include "stages/geometry/depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "stages/io/ply.h"
#include "tests/stages/io/format_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;
using tistsl::testing::scratch_dir;
using tistsl::testing::write_file;

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// cv::stereoRectify's Q for zero-disparity rectification with the right camera at x = +baseline.
cv::Mat rectified_q(double focal_px, double baseline, double cx, double cy) {
  return (cv::Mat_<double>(4, 4) << 1, 0, 0, -cx, 0, 1, 0, -cy, 0, 0, 0, focal_px, 0, 0,
          1.0 / baseline, 0);
}

TEST(Depth, DisparityToDepthMarksUnknownAsZero) {
  const cv::Mat disparity = (cv::Mat_<float>(1, 6) << 50.0f, 25.0f, 0.0f, -3.0f, kNan, kInf);
  const cv::Mat depth = disparity_to_depth(disparity, 1000.0, 5.0);
  ASSERT_EQ(depth.type(), CV_32FC1);
  const cv::Mat expected = (cv::Mat_<float>(1, 6) << 100.0f, 200.0f, 0, 0, 0, 0);
  EXPECT_EQ(cv::norm(depth, expected, cv::NORM_INF), 0.0);
}

TEST(Depth, DepthToDisparityInvertsDisparityToDepth) {
  cv::Mat disparity(8, 8, CV_32FC1);
  cv::randu(disparity, 0.5, 190.0);
  disparity.at<float>(3, 3) = 0.0f;
  const cv::Mat back =
      depth_to_disparity(disparity_to_depth(disparity, 1035.03, 4.143), 1035.03, 4.143);
  EXPECT_LT(cv::norm(back, disparity, cv::NORM_INF), 1e-4);
  EXPECT_EQ(back.at<float>(3, 3), 0.0f);
}

TEST(Depth, ConversionsRejectBadArguments) {
  const cv::Mat disparity(2, 2, CV_32FC1, cv::Scalar(1));
  for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(disparity_to_depth(disparity, bad, 1.0), std::invalid_argument);
    EXPECT_THROW(disparity_to_depth(disparity, 1.0, bad), std::invalid_argument);
    EXPECT_THROW(depth_to_disparity(disparity, bad, 1.0), std::invalid_argument);
  }
  EXPECT_THROW(disparity_to_depth(cv::Mat(), 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(disparity_to_depth(cv::Mat(2, 2, CV_64FC1), 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(depth_to_disparity(cv::Mat(2, 2, CV_16UC1), 1.0, 1.0), std::invalid_argument);
}

TEST(Depth, ReprojectMatchesPinholeModelAndMarksUnknownNan) {
  const cv::Mat Q = rectified_q(800.0, 4.0, 2.0, 1.0);
  cv::Mat disparity(3, 5, CV_32FC1, cv::Scalar(32.0f));
  disparity.at<float>(0, 0) = 0.0f;
  disparity.at<float>(2, 4) = kNan;
  const cv::Mat points = reproject_to_3d(disparity, Q);
  ASSERT_EQ(points.type(), CV_32FC3);
  const cv::Vec3f p = points.at<cv::Vec3f>(2, 3);
  EXPECT_FLOAT_EQ(p[2], 800.0f * 4.0f / 32.0f);
  EXPECT_FLOAT_EQ(p[0], (3 - 2.0f) * p[2] / 800.0f);
  EXPECT_FLOAT_EQ(p[1], (2 - 1.0f) * p[2] / 800.0f);
  EXPECT_TRUE(std::isnan(points.at<cv::Vec3f>(0, 0)[2]));
  EXPECT_TRUE(std::isnan(points.at<cv::Vec3f>(2, 4)[0]));
  const cv::Mat depth = disparity_to_depth(disparity, 800.0, 4.0);
  EXPECT_FLOAT_EQ(depth.at<float>(1, 1), points.at<cv::Vec3f>(1, 1)[2]);
}

TEST(Depth, ReprojectRejectsBadQ) {
  const cv::Mat disparity(2, 2, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(reproject_to_3d(disparity, cv::Mat::eye(3, 3, CV_64F)), std::invalid_argument);
  EXPECT_THROW(reproject_to_3d(disparity, cv::Mat::eye(4, 4, CV_32S)), std::invalid_argument);
  cv::Mat Q = rectified_q(800.0, 4.0, 2.0, 1.0);
  Q.at<double>(0, 3) = std::nan("");
  EXPECT_THROW(reproject_to_3d(disparity, Q), std::invalid_argument);
  EXPECT_THROW(reproject_to_3d(cv::Mat(2, 2, CV_16SC1), rectified_q(1, 1, 0, 0)),
               std::invalid_argument);
}

TEST(Depth, GeometryFromQ) {
  StereoGeometry geometry = geometry_from_q(rectified_q(1035.03, 4.143, 640, 512));
  EXPECT_DOUBLE_EQ(geometry.focal_px, 1035.03);
  EXPECT_NEAR(geometry.baseline, 4.143, 1e-12);
  EXPECT_EQ(geometry.Q.type(), CV_64FC1);
  EXPECT_EQ(geometry.units, "mm");
  cv::Mat flipped = rectified_q(500.0, 2.0, 0, 0);
  flipped.at<double>(3, 2) = -0.5;
  EXPECT_DOUBLE_EQ(geometry_from_q(flipped).baseline, 2.0);
  cv::Mat q32;
  rectified_q(500.0, 2.0, 0, 0).convertTo(q32, CV_32F);
  EXPECT_DOUBLE_EQ(geometry_from_q(q32).focal_px, 500.0);
}

TEST(Depth, GeometryFromQRejectsDegenerateQ) {
  cv::Mat Q = rectified_q(500.0, 2.0, 0, 0);
  Q.at<double>(3, 2) = 0.0;
  EXPECT_THROW(geometry_from_q(Q), std::invalid_argument);
  Q = rectified_q(-500.0, 2.0, 0, 0);
  EXPECT_THROW(geometry_from_q(Q), std::invalid_argument);
  EXPECT_THROW(geometry_from_q(cv::Mat()), std::invalid_argument);
}

TEST(Depth, ReadsScaredReprojectionJson) {
  const std::string path = scratch_dir("depth") + "/frame.json";
  write_file(path, R"({"reprojection-matrix": [[1.0, 0.0, 0.0, -642.5], [0.0, 1.0, 0.0, -520.5],
                      [0.0, 0.0, 0.0, 1000.0], [0.0, 0.0, 0.25, -0.0]]})");
  const StereoGeometry geometry = read_scared_reprojection(path);
  EXPECT_DOUBLE_EQ(geometry.focal_px, 1000.0);
  EXPECT_DOUBLE_EQ(geometry.baseline, 4.0);
  EXPECT_DOUBLE_EQ(geometry.Q.at<double>(0, 3), -642.5);
}

TEST(Depth, ScaredJsonRejectsBadFiles) {
  const std::string dir = scratch_dir("depth");
  expect_rejected([&] { read_scared_reprojection(dir + "/absent.json"); }, dir + "/absent.json",
                  "cannot open file");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{not json", "not valid JSON"},
      {R"({"other": 1})", "missing key 'reprojection-matrix'"},
      {R"({"reprojection-matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]]})", "4 rows"},
      {R"({"reprojection-matrix": [[1, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]]})",
       "row 0 must hold 4 numbers"},
      {R"({"reprojection-matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, "f"], [0, 0, 1, 0]]})",
       "row 2 must hold 4 numbers"},
      {R"({"reprojection-matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]})",
       "Q(3,2)"},
  };
  for (const auto& [text, rule] : cases) {
    write_file(dir + "/q.json", text);
    expect_rejected([&] { read_scared_reprojection(dir + "/q.json"); }, dir + "/q.json", rule);
  }
}

TEST(Depth, PointCloudKeepsKnownPixelsWithColourAndConfidence) {
  const cv::Mat Q = rectified_q(100.0, 2.0, 0.0, 0.0);
  const cv::Mat disparity = (cv::Mat_<float>(2, 2) << 10.0f, 0.0f, kNan, 20.0f);
  cv::Mat left(2, 2, CV_8UC3, cv::Scalar(1, 2, 3));
  left.at<cv::Vec3b>(1, 1) = cv::Vec3b(40, 50, 60);
  const cv::Mat confidence = (cv::Mat_<float>(2, 2) << 0.9f, 0.1f, 0.2f, 0.5f);
  const PointCloud cloud = disparity_to_point_cloud(disparity, left, Q, &confidence);
  ASSERT_EQ(cloud.points.size(), 2u);
  EXPECT_LT(cv::norm(cloud.points[0] - cv::Point3f(0.0f, 0.0f, 20.0f)), 1e-5);
  EXPECT_LT(cv::norm(cloud.points[1] - cv::Point3f(0.1f, 0.1f, 10.0f)), 1e-5);
  EXPECT_EQ(cloud.colors[1], cv::Vec3b(40, 50, 60));
  EXPECT_EQ(cloud.confidence, (std::vector<float>{0.9f, 0.5f}));
  EXPECT_TRUE(disparity_to_point_cloud(disparity, left, Q).confidence.empty());
}

TEST(Depth, WritePointCloudRoundTripsThroughPly) {
  const std::string path = scratch_dir("depth") + "/cloud.ply";
  const cv::Mat Q = rectified_q(100.0, 2.0, 1.0, 1.0);
  cv::Mat disparity(3, 4, CV_32FC1, cv::Scalar(5.0f));
  disparity.at<float>(0, 1) = -1.0f;
  const cv::Mat left(3, 4, CV_8UC3, cv::Scalar(9, 8, 7));
  write_point_cloud(path, disparity, left, Q);
  const PointCloud read = read_ply(path);
  EXPECT_EQ(read.points.size(), 11u);
  EXPECT_EQ(read.colors[0], cv::Vec3b(9, 8, 7));
  EXPECT_FLOAT_EQ(read.points[0].z, 40.0f);
}

TEST(Depth, PointCloudRejectsMismatchedInputs) {
  const cv::Mat Q = rectified_q(100.0, 2.0, 0.0, 0.0);
  const cv::Mat disparity(2, 2, CV_32FC1, cv::Scalar(1));
  const cv::Mat left(2, 2, CV_8UC3, cv::Scalar(0));
  EXPECT_THROW(disparity_to_point_cloud(disparity, cv::Mat(3, 2, CV_8UC3), Q),
               std::invalid_argument);
  EXPECT_THROW(disparity_to_point_cloud(disparity, cv::Mat(2, 2, CV_8UC1), Q),
               std::invalid_argument);
  const cv::Mat bad_confidence(2, 2, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(disparity_to_point_cloud(disparity, left, Q, &bad_confidence),
               std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
