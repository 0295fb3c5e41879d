// Coloured point clouds as binary little-endian PLY files (MeshLab, CloudCompare, Open3D read
// them).
//
// One `vertex` element with float x, y, z, uchar red, green, blue and, when present, float
// confidence, in that order. Coordinates are in the units of the calibration that produced them
// (millimetres for SCARED and Hamlyn). All functions are thread-safe for distinct paths.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace tistsl::stages {

struct PointCloud {
  std::vector<cv::Point3f> points;  // x, y, z in calibration units
  std::vector<cv::Vec3b> colors;    // one per point, BGR as in cv::Mat images (written as RGB)
  std::vector<float> confidence;    // empty, or one per point (written as property `confidence`)
};

// Writes `cloud` atomically (temporary file in the same directory, then rename). Throws
// std::invalid_argument when colors (or a non-empty confidence) do not have one entry per point,
// std::runtime_error naming the file when it cannot be written.
void write_ply(const std::string& path, const PointCloud& cloud);

// Reads a file with exactly the layout write_ply produces (comments allowed). Throws
// std::runtime_error naming the file and the rule for any other header, a vertex count beyond
// 1e9, truncated data or trailing bytes.
PointCloud read_ply(const std::string& path);

}  // namespace tistsl::stages
