// The format readers on the real stereo samples in ../shared/data (see its README.md): ground truth
// read with the right scale must explain the right image, and calibrations must give their
// published numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "stages/geometry/depth.h"
#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

const char* const kNoData = "../shared/data is absent: real-data test skipped";

bool has_data(const std::string& shared) { return std::filesystem::is_directory(shared + "/data"); }

cv::Mat read_gray(const std::string& path) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(image.empty()) << path;
  cv::Mat gray;
  image.convertTo(gray, CV_32F);
  return gray;
}

struct WarpErrors {
  double warped = 0.0;  // mean |left(x) - right(x - d)|, right sampled bilinearly
  double zero = 0.0;    // mean |left(x) - right(x)| on the same pixels
  int64_t pixels = 0;
};

// Over pixels with known disparity whose match x - d lies inside the right image.
WarpErrors warp_errors(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disparity) {
  WarpErrors errors;
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x < left.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      const double xr = x - static_cast<double>(d);
      if (!std::isfinite(d) || d <= 0.0f || xr < 0.0 || xr > right.cols - 1) continue;
      const int x0 = std::min(static_cast<int>(xr), right.cols - 2);
      const double t = xr - x0;
      const double sample = (1.0 - t) * right.at<float>(y, x0) + t * right.at<float>(y, x0 + 1);
      errors.warped += std::abs(left.at<float>(y, x) - sample);
      errors.zero += std::abs(left.at<float>(y, x) - right.at<float>(y, x));
      ++errors.pixels;
    }
  }
  errors.warped /= std::max<int64_t>(errors.pixels, 1);
  errors.zero /= std::max<int64_t>(errors.pixels, 1);
  return errors;
}

// Measured with the right scale: SCARED 5.4x, KITTI 4.7x, cones 5.4x, teddy 6.0x, venus 6.2x,
// tsukuba 5.1x.
void expect_disparity_explains_pair(const std::string& dir, const std::string& left,
                                    const std::string& right, const cv::Mat& disparity) {
  const cv::Mat left_gray = read_gray(dir + "/" + left);
  const cv::Mat right_gray = read_gray(dir + "/" + right);
  ASSERT_EQ(disparity.size(), left_gray.size()) << dir;
  const WarpErrors errors = warp_errors(left_gray, right_gray, disparity);
  EXPECT_GT(errors.pixels, 1000) << dir;
  EXPECT_GE(errors.zero, 3.0 * errors.warped)
      << dir << ": warped " << errors.warped << " vs zero disparity " << errors.zero;
  // Control: a scale off by 2x (measured ratios 1.2 to 1.3) must not pass the same bar.
  const WarpErrors halved = warp_errors(left_gray, right_gray, disparity * 0.5);
  EXPECT_LT(halved.zero, 3.0 * halved.warped) << dir;
}

TEST(RealData, ScaredTiffDisparityExplainsThePair) {
  TISTSL_REQUIRE_SHARED(shared);
  if (!has_data(shared)) GTEST_SKIP() << kNoData;
  const std::string dir = shared + "/data/scared_d1_k2_590x512";
  const cv::Mat disparity = read_float_tiff(dir + "/disparity.tiff");
  ASSERT_EQ(disparity.type(), CV_32FC1);
  EXPECT_EQ(disparity.size(), cv::Size(590, 512));
  expect_disparity_explains_pair(dir, "left.png", "right.png", disparity);
}

TEST(RealData, KittiPng16DisparityExplainsThePair) {
  TISTSL_REQUIRE_SHARED(shared);
  if (!has_data(shared)) GTEST_SKIP() << kNoData;
  const std::string dir = shared + "/data/kitti2015_000046";
  const cv::Mat disparity = read_png16_disparity(dir + "/disp_occ_0/000046_10.png");
  EXPECT_EQ(disparity.size(), cv::Size(1242, 375));
  expect_disparity_explains_pair(dir, "image_2/000046_10.png", "image_3/000046_10.png", disparity);
}

TEST(RealData, MiddleburyScaledDisparitiesExplainThePairs) {
  TISTSL_REQUIRE_SHARED(shared);
  if (!has_data(shared)) GTEST_SKIP() << kNoData;
  const std::string root = shared + "/data/middlebury_2003";
  struct Scene {
    const char* name;
    const char* left;
    const char* right;
    const char* truth;
    double scale;
  };
  const Scene scenes[] = {{"cones", "im2.png", "im6.png", "disp2.png", 4.0},
                          {"teddy", "im2.png", "im6.png", "disp2.png", 4.0},
                          {"venus", "im2.png", "im6.png", "disp2.pgm", 8.0},
                          {"tsukuba", "im3.png", "im4.png", "disp3.pgm", 16.0}};
  for (const Scene& scene : scenes) {
    const std::string dir = root + "/" + scene.name;
    const cv::Mat disparity = read_scaled_disparity(dir + "/" + scene.truth, scene.scale);
    expect_disparity_explains_pair(dir, scene.left, scene.right, disparity);
  }
}

float float_from_bits(uint32_t bits) {
  float value = 0.0f;
  std::memcpy(&value, &bits, 4);
  return value;
}

// Reference values read independently with Python's struct module from the raw file: data at byte
// 18 after the header 'Pf \n960 540 \n-1.0\n', '<f' at 18 + 4 * ((539 - y) * 960 + x).
TEST(RealData, SceneFlowPfmReadsExactly) {
  TISTSL_REQUIRE_SHARED(shared);
  if (!has_data(shared)) GTEST_SKIP() << kNoData;
  const cv::Mat disparity =
      read_pfm(shared + "/data/sceneflow_A-0032-0006/disparity/left/A-0032-0006.pfm");
  ASSERT_EQ(disparity.size(), cv::Size(960, 540));
  struct Pixel {
    int y;
    int x;
    uint32_t bits;
  };
  const Pixel pixels[] = {{0, 0, 0x418d6596u},     {0, 959, 0x429b65fbu},   {539, 0, 0x428ba466u},
                          {539, 959, 0x421421fdu}, {100, 200, 0x41ec75f9u}, {270, 480, 0x42cac355u},
                          {400, 777, 0x41b64e47u}};
  for (const Pixel& p : pixels) {
    EXPECT_EQ(disparity.at<float>(p.y, p.x), float_from_bits(p.bits)) << p.y << "," << p.x;
  }
  EXPECT_FLOAT_EQ(disparity.at<float>(0, 0), 17.674602508544922f);
}

TEST(RealData, ScaredFullResolutionQGivesFocalLengthAndBaseline) {
  TISTSL_REQUIRE_SHARED(shared);
  if (!has_data(shared)) GTEST_SKIP() << kNoData;
  const StereoGeometry geometry = read_scared_reprojection(
      shared + "/data/scared_d1_k1_f50_fullres/reprojection_data/frame_data000050.json");
  EXPECT_NEAR(geometry.focal_px, 1035.03, 0.01);
  EXPECT_NEAR(geometry.baseline, 4.143, 0.001);
  EXPECT_EQ(geometry.units, "mm");
  const cv::Mat disparity(1, 1, CV_32FC1, cv::Scalar(42.887f));
  const float depth =
      disparity_to_depth(disparity, geometry.focal_px, geometry.baseline).at<float>(0, 0);
  EXPECT_NEAR(depth, 100.0, 0.1);
  EXPECT_NEAR(geometry.focal_px * geometry.baseline, 4288.7, 0.1);
  const cv::Mat points = reproject_to_3d(disparity, geometry.Q);
  EXPECT_NEAR(points.at<cv::Vec3f>(0, 0)[2], 100.0, 0.1);
}

}  // namespace
}  // namespace tistsl::stages
