// SCARED XYZ point maps -> rectified disparity: exact on synthetic scenes with a known
// calibration, nearest point wins, unknown stays 0, and the TIFF's channel order is undone.
#include "stages/geometry/scared_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <string>
#include <vector>

#include "stages/io/float_tiff.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// A stereo camera with a rotated, offset right camera, rectified with cv::stereoRectify.
struct Rectification {
  cv::Mat K1, R1, P1, P2, Q;
  cv::Size size;
  double baseline = 0.0;
};

Rectification make_rectification(cv::Size size, double f, double baseline) {
  Rectification rect;
  rect.size = size;
  rect.baseline = baseline;
  rect.K1 = (cv::Mat_<double>(3, 3) << f, 0, size.width / 2.0, 0, f, size.height / 2.0, 0, 0, 1);
  const cv::Mat K2 = (cv::Mat_<double>(3, 3) << f * 1.01, 0, size.width / 2.0 + 2, 0, f * 1.01,
                      size.height / 2.0 - 1, 0, 0, 1);
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0.01, -0.03, 0.008), R);
  const cv::Mat T = (cv::Mat_<double>(3, 1) << -baseline, 0.02 * baseline, 0.01 * baseline);
  cv::Mat R2, zero = cv::Mat::zeros(1, 5, CV_64F);
  cv::stereoRectify(rect.K1, zero, K2, zero, size, R, T, rect.R1, R2, rect.P1, rect.P2, rect.Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0);
  return rect;
}

// The points of a rectified disparity map, moved into the unrectified left camera (p = R1^T q).
cv::Mat points_from_rectified(const cv::Mat& disparity, const Rectification& rect) {
  cv::Mat rectified;
  cv::reprojectImageTo3D(disparity, rectified, rect.Q, false, CV_32F);
  cv::Mat xyz(disparity.size(), CV_32FC3, cv::Scalar::all(kNaN));
  const cv::Matx33d r_t = cv::Matx33d(rect.R1).t();
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      if (disparity.at<float>(y, x) <= 0.0f) continue;
      const cv::Vec3f q = rectified.at<cv::Vec3f>(y, x);
      const cv::Vec3d p = r_t * cv::Vec3d(q[0], q[1], q[2]);
      xyz.at<cv::Vec3f>(y, x) = cv::Vec3f(p[0], p[1], p[2]);
    }
  }
  return xyz;
}

TEST(ScaredDepth, RecoversTheRectifiedDisparityItWasBuiltFrom) {
  const Rectification rect = make_rectification({160, 128}, 400.0, 5.0);
  cv::Mat disparity(rect.size, CV_32FC1);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const double bump =
          6.0 * std::exp(-((x - 80.0) * (x - 80.0) + (y - 60.0) * (y - 60.0)) / 300.0);
      disparity.at<float>(y, x) = static_cast<float>(12.0 + 0.05 * x + 0.02 * y + bump);
    }
  }
  disparity(cv::Rect(0, 0, 20, 10)).setTo(0.0f);  // unknown stays unknown
  const cv::Mat recovered = scared_points_to_disparity(points_from_rectified(disparity, rect),
                                                       rect.R1, rect.P1, rect.P2, rect.size);
  ASSERT_EQ(recovered.type(), CV_32FC1);
  ASSERT_EQ(recovered.size(), rect.size);
  double worst = 0.0;
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      worst = std::max(worst, static_cast<double>(
                                  std::abs(recovered.at<float>(y, x) - disparity.at<float>(y, x))));
    }
  }
  EXPECT_LT(worst, 1e-3);
}

// As SCARED records it: one point per UNRECTIFIED pixel, here on a slanted plane.
TEST(ScaredDepth, PlaneSeenFromTheUnrectifiedCameraGivesItsRectifiedDisparity) {
  const Rectification rect = make_rectification({160, 128}, 400.0, 5.0);
  const double z0 = 80.0, slope = 0.3;  // rectified plane Z = z0 + slope * X, mm
  const cv::Matx33d k_inv = cv::Matx33d(rect.K1).inv();
  const cv::Matx33d r1(rect.R1);
  cv::Mat xyz(rect.size, CV_32FC3);
  for (int y = 0; y < xyz.rows; ++y) {
    for (int x = 0; x < xyz.cols; ++x) {
      const cv::Vec3d ray = k_inv * cv::Vec3d(x, y, 1.0);
      const cv::Vec3d r = r1 * ray;
      const double t = z0 / (r[2] - slope * r[0]);
      xyz.at<cv::Vec3f>(y, x) = cv::Vec3f(t * ray[0], t * ray[1], t * ray[2]);
    }
  }
  const cv::Mat recovered = scared_points_to_disparity(xyz, rect.R1, rect.P1, rect.P2, rect.size);
  const double f = rect.P1.at<double>(0, 0), cx = rect.P1.at<double>(0, 2);
  const double baseline = -rect.P2.at<double>(0, 3) / rect.P2.at<double>(0, 0);
  EXPECT_NEAR(baseline, rect.baseline, 0.05);
  int known = 0;
  double worst = 0.0;
  for (int y = 0; y < recovered.rows; ++y) {
    for (int x = 0; x < recovered.cols; ++x) {
      const float d = recovered.at<float>(y, x);
      if (d <= 0.0f) continue;
      ++known;
      const double depth = z0 / (1.0 - slope * (x - cx) / f);
      worst = std::max(worst, std::abs(d - f * baseline / depth));
    }
  }
  // Splatting one point per unrectified pixel leaves holes (alpha = 0 zooms in): 81% are hit.
  EXPECT_GT(known, 0.75 * rect.size.area());
  EXPECT_LT(worst, 0.02);  // rounding to the nearest pixel moves a point by <= 0.5 px
}

// Identity rectification: f = 100 px, baseline 2 mm, principal point (4, 3), image 8x6.
struct Identity {
  cv::Mat R1 = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat P1 = (cv::Mat_<double>(3, 4) << 100, 0, 4, 0, 0, 100, 3, 0, 0, 0, 1, 0);
  cv::Mat P2 = (cv::Mat_<double>(3, 4) << 100, 0, 4, -200, 0, 100, 3, 0, 0, 0, 1, 0);
};

TEST(ScaredDepth, NearestPointWinsWhenSeveralLandOnOnePixel) {
  const Identity cam;
  for (int order = 0; order < 2; ++order) {
    cv::Mat xyz(1, 2, CV_32FC3);
    xyz.at<cv::Vec3f>(0, order) = cv::Vec3f(0.0f, 0.0f, 200.0f);
    xyz.at<cv::Vec3f>(0, 1 - order) = cv::Vec3f(0.001f, 0.0f, 100.0f);
    const cv::Mat d = scared_points_to_disparity(xyz, cam.R1, cam.P1, cam.P2, {8, 6});
    EXPECT_NEAR(d.at<float>(3, 4), 2.0f, 1e-5) << "order " << order;  // f * B / 100
    EXPECT_EQ(cv::countNonZero(d), 1);
  }
}

TEST(ScaredDepth, UnknownBehindAndOutsidePointsAreDropped) {
  const Identity cam;
  cv::Mat xyz(1, 6, CV_32FC3);
  xyz.at<cv::Vec3f>(0, 0) = cv::Vec3f(kNaN, kNaN, kNaN);
  xyz.at<cv::Vec3f>(0, 1) = cv::Vec3f(0.0f, 0.0f, -50.0f);
  xyz.at<cv::Vec3f>(0, 2) = cv::Vec3f(0.0f, 0.0f, 0.0f);
  xyz.at<cv::Vec3f>(0, 3) = cv::Vec3f(100.0f, 0.0f, 100.0f);  // x = 104: outside
  xyz.at<cv::Vec3f>(0, 4) = cv::Vec3f(0.0f, 0.0f, std::numeric_limits<float>::infinity());
  xyz.at<cv::Vec3f>(0, 5) = cv::Vec3f(-1.0f, 1.0f, 50.0f);  // (2, 5), d = 4
  const cv::Mat d = scared_points_to_disparity(xyz, cam.R1, cam.P1, cam.P2, {8, 6});
  EXPECT_EQ(cv::countNonZero(d), 1);
  EXPECT_NEAR(d.at<float>(5, 2), 4.0f, 1e-5);
}

TEST(ScaredDepth, BadArgumentsThrow) {
  const Identity cam;
  const cv::Mat xyz(2, 2, CV_32FC3, cv::Scalar::all(1.0f));
  EXPECT_THROW(scared_points_to_disparity(cv::Mat(), cam.R1, cam.P1, cam.P2, {8, 6}),
               std::invalid_argument);
  EXPECT_THROW(scared_points_to_disparity(cv::Mat(2, 2, CV_32FC1), cam.R1, cam.P1, cam.P2, {8, 6}),
               std::invalid_argument);
  EXPECT_THROW(scared_points_to_disparity(xyz, cam.P1, cam.P1, cam.P2, {8, 6}),
               std::invalid_argument);
  EXPECT_THROW(scared_points_to_disparity(xyz, cam.R1, cam.R1, cam.P2, {8, 6}),
               std::invalid_argument);
  EXPECT_THROW(scared_points_to_disparity(xyz, cam.R1, cam.P1, cam.P2, {0, 6}),
               std::invalid_argument);
  cv::Mat nan_r = cam.R1.clone();
  nan_r.at<double>(0, 0) = std::nan("");
  EXPECT_THROW(scared_points_to_disparity(xyz, nan_r, cam.P1, cam.P2, {8, 6}),
               std::invalid_argument);
}

void put16(std::string& out, uint16_t v) { out.append(reinterpret_cast<const char*>(&v), 2); }
void put32(std::string& out, uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); }

// A 2x1 float32 RGB-photometric TIFF whose samples are stored X, Y, Z per pixel, as tifffile
// writes SCARED's maps (little-endian host assumed, as the rest of the test data is).
std::string xyz_tiff(const std::vector<float>& samples) {
  struct Entry {
    uint16_t tag, type;
    uint32_t count, value;
  };
  const uint32_t bits_at = 146, format_at = 152, data_at = 158;
  const Entry entries[] = {{256, 3, 1, 2}, {257, 3, 1, 1},        {258, 3, 3, bits_at},
                           {259, 3, 1, 1}, {262, 3, 1, 2},        {273, 4, 1, data_at},
                           {277, 3, 1, 3}, {278, 3, 1, 1},        {279, 4, 1, 24},
                           {284, 3, 1, 1}, {339, 3, 3, format_at}};
  std::string out("II", 2);
  put16(out, 42);
  put32(out, 8);
  put16(out, 11);
  for (const Entry& e : entries) {
    put16(out, e.tag);
    put16(out, e.type);
    put32(out, e.count);
    if (e.type == 3 && e.count == 1) {
      put16(out, static_cast<uint16_t>(e.value));
      put16(out, 0);
    } else {
      put32(out, e.value);
    }
  }
  put32(out, 0);
  for (int i = 0; i < 3; ++i) put16(out, 32);  // BitsPerSample
  for (int i = 0; i < 3; ++i) put16(out, 3);   // SampleFormat: IEEE float
  for (float v : samples) out.append(reinterpret_cast<const char*>(&v), 4);
  return out;
}

TEST(ScaredDepth, PointMapReaderUndoesOpenCvChannelReversal) {
  const std::string path = tistsl::testing::scratch_dir("scared_xyz_tiff") + "/xyz.tiff";
  { std::ofstream(path, std::ios::binary) << xyz_tiff({1.0f, 2.0f, 3.0f, -4.0f, 5.0f, kNaN}); }
  const cv::Mat raw = read_float_tiff(path);
  ASSERT_EQ(raw.type(), CV_32FC3);
  EXPECT_EQ(raw.at<cv::Vec3f>(0, 0)[0], 3.0f);  // OpenCV: Z first
  const cv::Mat xyz = read_scared_point_map(path);
  ASSERT_EQ(xyz.type(), CV_32FC3);
  ASSERT_EQ(xyz.size(), cv::Size(2, 1));
  EXPECT_EQ(xyz.at<cv::Vec3f>(0, 0), cv::Vec3f(1.0f, 2.0f, 3.0f));
  EXPECT_EQ(xyz.at<cv::Vec3f>(0, 1)[0], -4.0f);
  EXPECT_EQ(xyz.at<cv::Vec3f>(0, 1)[1], 5.0f);
  EXPECT_TRUE(std::isnan(xyz.at<cv::Vec3f>(0, 1)[2]));
}

TEST(ScaredDepth, PointMapReaderRejectsOneChannelTiff) {
  const std::string path = tistsl::testing::scratch_dir("scared_xyz_gray") + "/d.tiff";
  write_float_tiff(path, cv::Mat(2, 2, CV_32FC1, cv::Scalar(1.0f)));
  try {
    read_scared_point_map(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'" + path + "': a SCARED point map must have 3 channels"),
              std::string::npos)
        << e.what();
  }
}

// The real SCARED disparity (590x512, sharp occlusion edges) through the unrectified camera of a
// SCARED-like calibration (f = 1035 / 2 px, baseline 4.143 mm) and back.
TEST(ScaredDepth, RealScaredDisparityRoundTripsThroughTheUnrectifiedCamera) {
  TISTSL_REQUIRE_SHARED(shared);
  const std::string path = shared + "/data/scared_d1_k2_590x512/disparity.tiff";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const cv::Mat disparity = read_float_tiff(path);
  const Rectification rect = make_rectification(disparity.size(), 1035.03 / 2.0, 4.143);
  const cv::Mat recovered = scared_points_to_disparity(points_from_rectified(disparity, rect),
                                                       rect.R1, rect.P1, rect.P2, rect.size);
  int known = 0, matched = 0;
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      if (!(d > 0.0f)) continue;
      ++known;
      if (std::abs(recovered.at<float>(y, x) - d) < 1e-3f) ++matched;
    }
  }
  EXPECT_GT(known, 100000);
  EXPECT_EQ(matched, known);
  EXPECT_EQ(cv::countNonZero(recovered), known);
}

}  // namespace
}  // namespace tistsl::stages
