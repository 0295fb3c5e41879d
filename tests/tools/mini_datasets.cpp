#include "tests/tools/mini_datasets.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "stages/io/float_tiff.h"
#include "stages/synth/synthetic_video.h"

namespace tistsl::testing {

namespace fs = std::filesystem;

namespace {

stages::SynthOptions synth_options(const MiniDatasetOptions& options, uint64_t seed) {
  stages::SynthOptions synth;
  synth.width = options.width;
  synth.height = options.height;
  synth.frames = options.frames;
  synth.seed = seed;
  return synth;
}

void write_image(const fs::path& path, const cv::Mat& image) {
  fs::create_directories(path.parent_path());
  if (!cv::imwrite(path.string(), image)) {
    throw std::runtime_error("mini dataset: cannot write '" + path.string() + "'");
  }
}

// Disparity (px) -> per-pixel X, Y, Z (mm) of the left camera, NaN where unknown.
cv::Mat points_from_disparity(const cv::Mat& disparity, double f, double baseline) {
  const double cx = (disparity.cols - 1) / 2.0, cy = (disparity.rows - 1) / 2.0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat xyz(disparity.size(), CV_32FC3, cv::Scalar(nan, nan, nan));
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      if (!(d > 0.0f)) continue;
      const double z = f * baseline / d;
      xyz.at<cv::Vec3f>(y, x) = cv::Vec3f((x - cx) * z / f, (y - cy) * z / f, z);
    }
  }
  return xyz;
}

// SCARED stores X, Y, Z; OpenCV (and write_float_tiff) reverse the channels, so hand it Z, Y, X.
void write_point_map(const fs::path& path, const cv::Mat& xyz) {
  fs::create_directories(path.parent_path());
  cv::Mat zyx;
  cv::cvtColor(xyz, zyx, cv::COLOR_BGR2RGB);
  stages::write_float_tiff(path.string(), zyx);
}

void write_calibration(const fs::path& path, const stages::SyntheticVideo& video) {
  const cv::Mat K = video.camera_matrix();
  const cv::Mat D = cv::Mat::zeros(1, 5, CV_64F);
  const cv::Mat R = cv::Mat::eye(3, 3, CV_64F);
  const cv::Mat T = (cv::Mat_<double>(3, 1) << -video.options().baseline_mm, 0.0, 0.0);
  cv::FileStorage file(path.string(), cv::FileStorage::WRITE);
  file << "M1" << K << "D1" << D << "M2" << K << "D2" << D << "R" << R << "T" << T;
}

void write_keyframe(const fs::path& dir, const stages::SyntheticVideo& video) {
  fs::create_directories(dir / "data");
  write_calibration(dir / "endoscope_calibration.yaml", video);
  const double f = video.geometry().focal_px, baseline = video.options().baseline_mm;
  const cv::Size size = video.image_size();
  cv::VideoWriter writer((dir / "data" / "rgb.mp4").string(),
                         cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 25.0,
                         cv::Size(size.width, 2 * size.height));
  if (!writer.isOpened()) throw std::runtime_error("mini dataset: cannot write rgb.mp4");
  for (int t = 0; t < video.options().frames; ++t) {
    const stages::SynthFrame frame = video.render(t);
    const cv::Mat xyz = points_from_disparity(frame.disparity, f, baseline);
    if (t == 0) {
      write_image(dir / "Left_Image.png", frame.left);
      write_image(dir / "Right_Image.png", frame.right);
      write_point_map(dir / "left_depth_map.tiff", xyz);
    }
    char name[64];
    std::snprintf(name, sizeof name, "scene_points%06d.tiff", t);
    write_point_map(dir / "data" / "scene_points" / name, xyz);
    cv::Mat stacked;
    cv::vconcat(frame.left, frame.right, stacked);
    writer.write(stacked);
  }
}

void write_hamlyn_sequence(const fs::path& dir, const stages::SyntheticVideo& video) {
  const double f = video.geometry().focal_px, baseline = video.options().baseline_mm;
  const cv::Size size = video.image_size();
  fs::create_directories(dir);
  std::ofstream intrinsics(dir / "intrinsics.txt");
  intrinsics << f << " 0 " << (size.width - 1) / 2.0 << " " << -f * baseline << "\n0 " << f << " "
             << (size.height - 1) / 2.0 << " 0\n0 0 1 0\n";
  for (int t = 0; t < video.options().frames; ++t) {
    const stages::SynthFrame frame = video.render(t);
    char name[64];
    std::snprintf(name, sizeof name, "%010d.png", t);
    write_image(dir / "image01" / name, frame.left);
    write_image(dir / "image02" / name, frame.right);
    cv::Mat depth(frame.disparity.size(), CV_16UC1, cv::Scalar(0));
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) {
        const float d = frame.disparity.at<float>(y, x);
        if (d > 0.0f) depth.at<uint16_t>(y, x) = cv::saturate_cast<uint16_t>(f * baseline / d);
      }
    }
    write_image(dir / "depth01" / name, depth);
  }
}

}  // namespace

void write_mini_scared(const std::string& root, const std::vector<int>& subjects,
                       const MiniDatasetOptions& options) {
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    const stages::SyntheticVideo video(synth_options(options, options.seed + i));
    write_keyframe(fs::path(root) / ("dataset_" + std::to_string(subjects[i])) / "keyframe_1",
                   video);
  }
}

void write_mini_hamlyn(const std::string& root, const std::vector<std::string>& sequences,
                       const MiniDatasetOptions& options) {
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const stages::SyntheticVideo video(synth_options(options, options.seed + i));
    write_hamlyn_sequence(fs::path(root) / sequences[i], video);
  }
}

}  // namespace tistsl::testing
