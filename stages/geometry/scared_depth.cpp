#include "stages/geometry/scared_depth.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "stages/io/float_tiff.h"

namespace tistsl::stages {

namespace {

cv::Mat checked_matrix(const char* name, const cv::Mat& matrix, int rows, int cols) {
  if (matrix.rows != rows || matrix.cols != cols || matrix.channels() != 1 ||
      (matrix.depth() != CV_32F && matrix.depth() != CV_64F)) {
    throw std::invalid_argument(std::string("scared_points_to_disparity: ") + name + " must be a " +
                                std::to_string(rows) + "x" + std::to_string(cols) +
                                " CV_32F or CV_64F matrix");
  }
  cv::Mat m64;
  matrix.convertTo(m64, CV_64F);
  if (!cv::checkRange(m64)) {
    throw std::invalid_argument(std::string("scared_points_to_disparity: ") + name +
                                " must be finite");
  }
  return m64;
}

struct Projection {
  double r[9];    // R1, row-major
  double p1[12];  // P1, row-major
  double p2[12];  // P2, row-major
};

Projection make_projection(const cv::Mat& R1, const cv::Mat& P1, const cv::Mat& P2) {
  Projection projection{};
  const cv::Mat r = checked_matrix("R1", R1, 3, 3);
  const cv::Mat p1 = checked_matrix("P1", P1, 3, 4);
  const cv::Mat p2 = checked_matrix("P2", P2, 3, 4);
  for (int i = 0; i < 9; ++i) projection.r[i] = r.at<double>(i / 3, i % 3);
  for (int i = 0; i < 12; ++i) {
    projection.p1[i] = p1.at<double>(i / 4, i % 4);
    projection.p2[i] = p2.at<double>(i / 4, i % 4);
  }
  return projection;
}

// Homogeneous projection of the rectified point q with a row-major 3x4 matrix p: (x, y, w).
void project(const double* p, const double* q, double* out) {
  for (int row = 0; row < 3; ++row) {
    out[row] = p[4 * row] * q[0] + p[4 * row + 1] * q[1] + p[4 * row + 2] * q[2] + p[4 * row + 3];
  }
}

// Splats one point into the disparity and nearest-Z buffers.
void splat(const Projection& projection, const cv::Vec3f& point, cv::Mat& disparity,
           cv::Mat& nearest) {
  if (!std::isfinite(point[0]) || !std::isfinite(point[1]) || !std::isfinite(point[2]) ||
      point[2] <= 0.0f) {
    return;
  }
  const double* r = projection.r;
  const double q[3] = {r[0] * point[0] + r[1] * point[1] + r[2] * point[2],
                       r[3] * point[0] + r[4] * point[1] + r[5] * point[2],
                       r[6] * point[0] + r[7] * point[1] + r[8] * point[2]};
  if (q[2] <= 0.0) return;
  double left[3], right[3];
  project(projection.p1, q, left);
  project(projection.p2, q, right);
  if (left[2] <= 0.0 || right[2] <= 0.0) return;
  const double xl = left[0] / left[2];
  const double yl = left[1] / left[2];
  const double d = xl - right[0] / right[2];
  const double u = std::round(xl), v = std::round(yl);
  if (!(d > 0.0) || u < 0.0 || v < 0.0 || u >= disparity.cols || v >= disparity.rows) return;
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  float& z = nearest.at<float>(y, x);
  if (q[2] < z) {
    z = static_cast<float>(q[2]);
    disparity.at<float>(y, x) = static_cast<float>(d);
  }
}

}  // namespace

cv::Mat read_scared_point_map(const std::string& path) {
  const cv::Mat zyx = read_float_tiff(path);
  if (zyx.type() != CV_32FC3) {
    throw std::runtime_error("TIFF '" + path +
                             "': a SCARED point map must have 3 channels (X, Y, Z), got " +
                             std::to_string(zyx.channels()));
  }
  cv::Mat xyz;
  cv::cvtColor(zyx, xyz, cv::COLOR_BGR2RGB);
  return xyz;
}

cv::Mat scared_points_to_disparity(const cv::Mat& xyz, const cv::Mat& R1, const cv::Mat& P1,
                                   const cv::Mat& P2, cv::Size size) {
  if (xyz.empty() || xyz.type() != CV_32FC3) {
    throw std::invalid_argument(
        "scared_points_to_disparity: points must be a non-empty CV_32FC3 matrix (X, Y, Z)");
  }
  if (size.width <= 0 || size.height <= 0) {
    throw std::invalid_argument("scared_points_to_disparity: the output size must be positive");
  }
  const Projection projection = make_projection(R1, P1, P2);
  cv::Mat disparity = cv::Mat::zeros(size, CV_32FC1);
  cv::Mat nearest(size, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  for (int y = 0; y < xyz.rows; ++y) {
    const cv::Vec3f* row = xyz.ptr<cv::Vec3f>(y);
    for (int x = 0; x < xyz.cols; ++x) splat(projection, row[x], disparity, nearest);
  }
  return disparity;
}

cv::Mat scared_points_to_disparity(const cv::Mat& xyz, const Rectifier& rectifier) {
  return scared_points_to_disparity(xyz, rectifier.R1(), rectifier.P1(), rectifier.P2(),
                                    rectifier.size());
}

}  // namespace tistsl::stages
