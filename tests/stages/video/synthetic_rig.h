// A synthetic unrectified stereo rig for rectification tests: two distorted, slightly rotated
// cameras looking at a textured slanted plane, rendered by ray casting, so that the ground truth
// (vertical alignment and disparity after rectification) is known without calling the code under
// test. Header-only; shared by the geometry, video and tool tests.
//
// Frames: the "true" rectified left frame has x along the baseline; camera i sees it through the
// rotation R_true_i (true rectified <- camera i). The right camera centre sits at (+baseline, 0,
// 0). Then x_2 = R_true_2^T (R_true_1 x_1 - b), so R = R_true_2^T R_true_1 and T = -R_true_2^T b.
#pragma once

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "stages/geometry/calibration.h"
#include "stages/geometry/rectification.h"

namespace tistsl::testing {

struct SyntheticRig {
  cv::Size size{320, 240};
  stages::StereoCalibration calibration;    // the raw cameras
  cv::Matx33d true_1, true_2;               // true rectified <- camera 1 / camera 2
  double baseline = 5.0;                    // mm
  double z0 = 100.0, zx = 0.15, zy = -0.1;  // plane Z = z0 + zx X + zy Y in the true frame, mm
  double texels_per_mm = 6.0;
  cv::Mat texture;  // CV_8UC3
};

inline cv::Matx33d rotation(double x, double y, double z) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(x, y, z), R);
  return R;
}

// Blobs of a few pixels at several scales, in colour: ORB finds plenty of corners on it.
inline cv::Mat random_texture(int side, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat texture = cv::Mat::zeros(side, side, CV_32FC3);
  for (int cells : {side / 32, side / 8}) {
    cv::Mat noise(cells, cells, CV_32FC3);
    rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::Mat up;
    cv::resize(noise, up, texture.size(), 0, 0, cv::INTER_CUBIC);
    texture += up;
  }
  cv::Mat out;
  texture.convertTo(out, CV_8UC3, 127.5, 0.0);
  return out;
}

inline SyntheticRig make_rig(unsigned seed = 7) {
  SyntheticRig rig;
  rig.true_1 = rotation(0.02, -0.03, 0.012);
  rig.true_2 = rotation(-0.018, 0.025, -0.02);
  auto& c = rig.calibration;
  c.K1 = (cv::Mat_<double>(3, 3) << 310, 0, 163, 0, 308, 118, 0, 0, 1);
  c.K2 = (cv::Mat_<double>(3, 3) << 304, 0, 156, 0, 305, 124, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.12, 0.03, 0.001, -0.0005, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.08, 0.01, -0.001, 0.0008, 0);
  c.R = cv::Mat(rig.true_2.t() * rig.true_1).clone();
  c.T = cv::Mat(-(rig.true_2.t() * cv::Vec3d(rig.baseline, 0, 0))).clone();
  c.image_size = rig.size;
  rig.texture = random_texture(1024, seed);
  return rig;
}

// Texture sampling position of the plane point hit by the ray origin + t * direction (true frame).
inline cv::Point3d hit_plane(const SyntheticRig& rig, const cv::Vec3d& origin,
                             const cv::Vec3d& direction) {
  const double t = (rig.z0 + rig.zx * origin[0] + rig.zy * origin[1] - origin[2]) /
                   (direction[2] - rig.zx * direction[0] - rig.zy * direction[1]);
  const cv::Vec3d p = origin + t * direction;
  return {p[0], p[1], p[2]};
}

// Renders the raw view of camera `which` (1 or 2) by casting a ray through every pixel.
inline cv::Mat render_view(const SyntheticRig& rig, int which) {
  const auto& c = rig.calibration;
  std::vector<cv::Point2f> pixels, normalised;
  for (int y = 0; y < rig.size.height; ++y)
    for (int x = 0; x < rig.size.width; ++x) pixels.emplace_back(x, y);
  cv::undistortPoints(pixels, normalised, which == 1 ? c.K1 : c.K2, which == 1 ? c.D1 : c.D2);
  const cv::Matx33d& to_true = which == 1 ? rig.true_1 : rig.true_2;
  const cv::Vec3d origin = which == 1 ? cv::Vec3d(0, 0, 0) : cv::Vec3d(rig.baseline, 0, 0);
  cv::Mat map_x(rig.size, CV_32FC1), map_y(rig.size, CV_32FC1);
  const double centre = rig.texture.cols / 2.0;
  for (std::size_t i = 0; i < normalised.size(); ++i) {
    const cv::Vec3d ray = to_true * cv::Vec3d(normalised[i].x, normalised[i].y, 1.0);
    const cv::Point3d p = hit_plane(rig, origin, ray);
    map_x.at<float>(static_cast<int>(i)) = static_cast<float>(centre + p.x * rig.texels_per_mm);
    map_y.at<float>(static_cast<int>(i)) = static_cast<float>(centre + p.y * rig.texels_per_mm);
  }
  cv::Mat view;
  cv::remap(rig.texture, view, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return view;
}

// Left disparity (CV_32FC1, px) of the plane in the rectified frame that `rectifier` produces.
inline cv::Mat disparity_after(const SyntheticRig& rig, const stages::Rectifier& rectifier) {
  const cv::Matx33d K = cv::Matx33d(cv::Mat(rectifier.P1()(cv::Rect(0, 0, 3, 3))));
  const cv::Matx33d R1 = cv::Matx33d(rectifier.R1());
  const cv::Matx33d to_true = rig.true_1 * R1.t();  // true rectified <- rectifier's frame
  const double f = K(0, 0);
  const cv::Matx33d K_inv = K.inv();
  cv::Mat disparity(rectifier.size(), CV_32FC1);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const cv::Vec3d ray = to_true * (K_inv * cv::Vec3d(x, y, 1.0));
      const cv::Point3d p = hit_plane(rig, cv::Vec3d(0, 0, 0), ray);
      const cv::Vec3d q = to_true.t() * cv::Vec3d(p.x, p.y, p.z);
      disparity.at<float>(y, x) = static_cast<float>(f * rig.baseline / q[2]);
    }
  }
  return disparity;
}

}  // namespace tistsl::testing
