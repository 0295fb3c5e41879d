#include "stages/geometry/depth.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

namespace tistsl::stages {

namespace {

bool is_known(float value) { return std::isfinite(value) && value > 0.0f; }

void check_map(const char* function, const char* name, const cv::Mat& map) {
  if (map.empty() || map.type() != CV_32FC1) {
    throw std::invalid_argument(std::string(function) + ": " + name +
                                " must be a non-empty CV_32FC1 matrix");
  }
}

void check_positive(const char* function, const char* name, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string(function) + ": " + name +
                                " must be finite and positive, got " + std::to_string(value));
  }
}

// Depth and disparity are the same reciprocal map: out = f * B / in, unknown -> 0.
cv::Mat reciprocal_map(const cv::Mat& in, double focal_px, double baseline) {
  const double product = focal_px * baseline;
  cv::Mat out(in.size(), CV_32FC1);
  for (int y = 0; y < in.rows; ++y) {
    const float* src = in.ptr<float>(y);
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < in.cols; ++x) {
      const double value = is_known(src[x]) ? product / src[x] : 0.0;
      dst[x] = std::isfinite(static_cast<float>(value)) ? static_cast<float>(value) : 0.0f;
    }
  }
  return out;
}

cv::Mat checked_q(const char* function, const cv::Mat& Q) {
  if (Q.rows != 4 || Q.cols != 4 || (Q.type() != CV_32FC1 && Q.type() != CV_64FC1)) {
    throw std::invalid_argument(std::string(function) +
                                ": Q must be a 4x4 CV_32FC1 or CV_64FC1 "
                                "matrix");
  }
  cv::Mat q64;
  Q.convertTo(q64, CV_64F);
  if (!cv::checkRange(q64)) {
    throw std::invalid_argument(std::string(function) + ": Q must be finite");
  }
  return q64;
}

[[noreturn]] void fail_json(const std::string& path, const std::string& rule) {
  throw std::runtime_error("reprojection JSON '" + path + "': " + rule);
}

cv::Mat q_from_json(const std::string& path, const nlohmann::json& document) {
  const std::string key = "reprojection-matrix";
  if (!document.is_object() || !document.contains(key)) {
    fail_json(path, "missing key '" + key + "'");
  }
  const nlohmann::json& rows = document[key];
  if (!rows.is_array() || rows.size() != 4) fail_json(path, "'" + key + "' must have 4 rows");
  cv::Mat Q(4, 4, CV_64FC1);
  for (int r = 0; r < 4; ++r) {
    const nlohmann::json& row = rows[r];
    const bool numbers =
        row.is_array() && row.size() == 4 &&
        std::all_of(row.begin(), row.end(), [](const nlohmann::json& v) { return v.is_number(); });
    if (!numbers) {
      fail_json(path, "'" + key + "' row " + std::to_string(r) + " must hold 4 numbers");
    }
    for (int c = 0; c < 4; ++c) Q.at<double>(r, c) = row[c].get<double>();
  }
  return Q;
}

}  // namespace

cv::Mat disparity_to_depth(const cv::Mat& disparity, double focal_px, double baseline) {
  check_map("disparity_to_depth", "disparity", disparity);
  check_positive("disparity_to_depth", "focal_px", focal_px);
  check_positive("disparity_to_depth", "baseline", baseline);
  return reciprocal_map(disparity, focal_px, baseline);
}

cv::Mat depth_to_disparity(const cv::Mat& depth, double focal_px, double baseline) {
  check_map("depth_to_disparity", "depth", depth);
  check_positive("depth_to_disparity", "focal_px", focal_px);
  check_positive("depth_to_disparity", "baseline", baseline);
  return reciprocal_map(depth, focal_px, baseline);
}

cv::Mat reproject_to_3d(const cv::Mat& disparity, const cv::Mat& Q) {
  check_map("reproject_to_3d", "disparity", disparity);
  const cv::Mat q64 = checked_q("reproject_to_3d", Q);
  cv::Mat points;
  cv::reprojectImageTo3D(disparity, points, q64, /*handleMissingValues=*/false, CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    cv::Vec3f* p = points.ptr<cv::Vec3f>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const bool finite =
          std::isfinite(p[x][0]) && std::isfinite(p[x][1]) && std::isfinite(p[x][2]);
      if (!is_known(d[x]) || !finite) p[x] = cv::Vec3f(nan, nan, nan);
    }
  }
  return points;
}

StereoGeometry geometry_from_q(const cv::Mat& Q) {
  StereoGeometry geometry;
  geometry.Q = checked_q("geometry_from_q", Q);
  geometry.focal_px = geometry.Q.at<double>(2, 3);
  const double inverse_baseline = geometry.Q.at<double>(3, 2);
  if (geometry.focal_px <= 0.0 || inverse_baseline == 0.0) {
    throw std::invalid_argument(
        "geometry_from_q: Q(2,3) (focal length) must be positive and "
        "Q(3,2) (1 / baseline, signed) non-zero, got " +
        std::to_string(geometry.focal_px) + " and " + std::to_string(inverse_baseline));
  }
  geometry.baseline = 1.0 / std::abs(inverse_baseline);
  return geometry;
}

StereoGeometry read_scared_reprojection(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail_json(path, "cannot open file");
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail_json(path, std::string("not valid JSON: ") + e.what());
  }
  const cv::Mat Q = q_from_json(path, document);
  try {
    return geometry_from_q(Q);
  } catch (const std::invalid_argument& e) {
    fail_json(path, e.what());
  }
}

PointCloud disparity_to_point_cloud(const cv::Mat& disparity, const cv::Mat& left_bgr,
                                    const cv::Mat& Q, const cv::Mat* confidence) {
  const cv::Mat points = reproject_to_3d(disparity, Q);
  if (left_bgr.type() != CV_8UC3 || left_bgr.size() != disparity.size()) {
    throw std::invalid_argument(
        "disparity_to_point_cloud: left_bgr must be CV_8UC3 of the "
        "disparity's size");
  }
  if (confidence != nullptr &&
      (confidence->type() != CV_32FC1 || confidence->size() != disparity.size())) {
    throw std::invalid_argument(
        "disparity_to_point_cloud: confidence must be CV_32FC1 of the "
        "disparity's size");
  }
  PointCloud cloud;
  for (int y = 0; y < points.rows; ++y) {
    for (int x = 0; x < points.cols; ++x) {
      const cv::Vec3f& p = points.at<cv::Vec3f>(y, x);
      if (std::isnan(p[0])) continue;
      cloud.points.emplace_back(p[0], p[1], p[2]);
      cloud.colors.push_back(left_bgr.at<cv::Vec3b>(y, x));
      if (confidence != nullptr) cloud.confidence.push_back(confidence->at<float>(y, x));
    }
  }
  return cloud;
}

void write_point_cloud(const std::string& path, const cv::Mat& disparity, const cv::Mat& left_bgr,
                       const cv::Mat& Q, const cv::Mat* confidence) {
  write_ply(path, disparity_to_point_cloud(disparity, left_bgr, Q, confidence));
}

}  // namespace tistsl::stages
