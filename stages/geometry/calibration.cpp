#include "stages/geometry/calibration.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

constexpr double kRectifiedTolerance = 1e-9;
// Far above any calibration matrix (3x3, distortion up to 1x14); see check_matrix_node.
constexpr int kMaxMatrixSide = 64;

std::string shape_of(const cv::Mat& m) {
  return std::to_string(m.rows) + "x" + std::to_string(m.cols);
}

bool is_distortion_length(int n) { return n == 4 || n == 5 || n == 8 || n == 12 || n == 14; }

// The first rule `c` breaks, or an empty string. Shared by the reader (runtime_error) and the
// in-memory validation (invalid_argument), so both speak the same words.
std::string calibration_problem(const StereoCalibration& c) {
  const std::pair<const char*, const cv::Mat*> matrices[] = {
      {"K1", &c.K1}, {"D1", &c.D1}, {"K2", &c.K2}, {"D2", &c.D2}, {"R", &c.R}, {"T", &c.T}};
  for (const auto& [key, m] : matrices) {
    if (m->empty()) return "key '" + std::string(key) + "' is empty";
    if (m->type() != CV_64FC1) return "key '" + std::string(key) + "' must be CV_64FC1";
    if (!cv::checkRange(*m))
      return "key '" + std::string(key) + "' holds a value that is not finite";
  }
  if (c.K1.size() != cv::Size(3, 3)) return "key 'K1' must be 3x3, got " + shape_of(c.K1);
  if (c.K2.size() != cv::Size(3, 3)) return "key 'K2' must be 3x3, got " + shape_of(c.K2);
  if (c.D1.rows != 1 || !is_distortion_length(c.D1.cols))
    return "key 'D1' must be 1xN with N in {4,5,8,12,14}, got " + shape_of(c.D1);
  if (c.D2.rows != 1 || !is_distortion_length(c.D2.cols))
    return "key 'D2' must be 1xN with N in {4,5,8,12,14}, got " + shape_of(c.D2);
  if (c.R.size() != cv::Size(3, 3)) return "key 'R' must be 3x3, got " + shape_of(c.R);
  if (c.T.size() != cv::Size(1, 3)) return "key 'T' must be 3x1, got " + shape_of(c.T);
  if (c.K1.at<double>(0, 0) <= 0 || c.K1.at<double>(1, 1) <= 0)
    return "key 'K1' must have positive focal lengths";
  if (c.K2.at<double>(0, 0) <= 0 || c.K2.at<double>(1, 1) <= 0)
    return "key 'K2' must have positive focal lengths";
  if (cv::norm(c.R * c.R.t(), cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF) > 1e-3 ||
      std::abs(cv::determinant(c.R) - 1.0) > 1e-3)
    return "key 'R' is not a rotation matrix";
  if (cv::norm(c.T) <= 0) return "key 'T' must not be zero";
  if (c.image_size.width < 0 || c.image_size.height < 0) return "image size must not be negative";
  return {};
}

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error("calibration '" + path + "': " + rule);
}

// OpenCV 4.6 allocates an `!!opencv-matrix` of the declared rows x cols before it compares them
// with the data, and overflows a stack buffer on an `!!opencv-nd-matrix` with more than 32 sizes
// (both found by tests/fuzz/fuzz_calibration), so only small 2-D matrices reach `node >> m`.
void check_matrix_node(const cv::FileNode& node, const std::string& path, const std::string& key) {
  if (!node.isMap() || !node["sizes"].empty()) {
    fail(path, "key '" + key + "' is not a matrix (a map of rows, cols, dt and data)");
  }
  const cv::FileNode rows = node["rows"], cols = node["cols"];
  if (!rows.isInt() || !cols.isInt() || static_cast<int>(rows) < 0 ||
      static_cast<int>(rows) > kMaxMatrixSide || static_cast<int>(cols) < 0 ||
      static_cast<int>(cols) > kMaxMatrixSide) {
    fail(path,
         "key '" + key + "' must declare rows and cols in 0.." + std::to_string(kMaxMatrixSide));
  }
}

// Reads the first of `keys` that is present as a CV_64F matrix; empty when none is present.
cv::Mat read_matrix(const cv::FileStorage& fs, const std::string& path,
                    std::initializer_list<const char*> keys, std::string& found) {
  for (const char* key : keys) {
    const cv::FileNode node = fs[key];
    if (node.empty()) continue;
    found = key;
    check_matrix_node(node, path, found);
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception&) {
      m.release();
    }
    if (m.empty() || m.channels() != 1) fail(path, "key '" + found + "' is not a matrix");
    cv::Mat m64;
    m.convertTo(m64, CV_64F);
    return m64;
  }
  std::string names;
  for (const char* key : keys) names += (names.empty() ? "'" : " or '") + std::string(key) + "'";
  fail(path, "missing key " + names);
}

cv::Size read_image_size(const cv::FileStorage& fs, const std::string& path) {
  for (const char* key : {"image_size", "imageSize"}) {
    const cv::FileNode node = fs[key];
    if (node.empty()) continue;
    if (!node.isSeq() || node.size() != 2)
      fail(path, "key '" + std::string(key) + "' must be [width, height]");
    return {static_cast<int>(node[0]), static_cast<int>(node[1])};
  }
  if (!fs["width"].empty() && !fs["height"].empty())
    return {static_cast<int>(fs["width"]), static_cast<int>(fs["height"])};
  return {};
}

// Distortion as one row, T as one column, a Rodrigues vector R as its 3x3 matrix: OpenCV accepts
// each of these spellings, so calibration files use all of them.
void normalise_shapes(StereoCalibration& c, const std::string& path) {
  for (const auto& [d, key] : {std::pair<cv::Mat*, const char*>{&c.D1, "D1"}, {&c.D2, "D2"}}) {
    if (d->rows == 1 || d->cols == 1) *d = d->reshape(1, 1).clone();
    if (d->rows != 1 || !is_distortion_length(d->cols))
      fail(path, "key '" + std::string(key) + "' must be 1xN with N in {4,5,8,12,14}, got " +
                     shape_of(*d));
  }
  if (c.T.total() == 3) c.T = c.T.reshape(1, 3).clone();
  if (c.R.total() == 3 && cv::checkRange(c.R)) {
    cv::Mat rotation;
    cv::Rodrigues(c.R.reshape(1, 3), rotation);
    c.R = rotation;
  }
}

// OpenCV 4.6's YAML parser loops forever when a document ends before the file does (at a `...`
// line, or at a line indented less than the first key) and the text after it starts with a lone
// '-' (found by tests/fuzz/fuzz_calibration). A calibration file is one document whose keys start
// in column 0, so any other layout is refused before OpenCV parses it. XML is not affected.
void check_yaml_layout(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, "calibration");
  const std::string_view text(bytes.data(), bytes.size());
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos || text[first] == '<') return;
  bool before_first_key = true;
  for (size_t pos = 0; pos < text.size();) {
    const size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    const size_t content = line.find_first_not_of(" \t\r");
    if (content == std::string_view::npos || line[content] == '#' || line[0] == '%') continue;
    if (line.substr(0, 3) == "...") fail(path, "a YAML document end '...' is not supported");
    if (line.substr(0, 3) == "---") {
      const size_t rest = line.find_first_not_of(" \t\r", 3);
      if (rest != std::string_view::npos && line[rest] != '#')
        fail(path, "'---' must stand alone on its line");
      continue;
    }
    if (before_first_key && content != 0) fail(path, "the first key must start in column 0");
    before_first_key = false;
  }
}

// The keys of an opened file, as read_calibration documents them.
StereoCalibration read_keys(const cv::FileStorage& fs, const std::string& path) {
  StereoCalibration c;
  std::string key;
  const std::string shape_rule = " must be 3x3, got ";
  c.K1 = read_matrix(fs, path, {"M1", "K1"}, key);
  if (c.K1.size() != cv::Size(3, 3)) fail(path, "key '" + key + "'" + shape_rule + shape_of(c.K1));
  c.D1 = read_matrix(fs, path, {"D1"}, key);
  c.K2 = read_matrix(fs, path, {"M2", "K2"}, key);
  if (c.K2.size() != cv::Size(3, 3)) fail(path, "key '" + key + "'" + shape_rule + shape_of(c.K2));
  c.D2 = read_matrix(fs, path, {"D2"}, key);
  c.R = read_matrix(fs, path, {"R"}, key);
  c.T = read_matrix(fs, path, {"T"}, key);
  if (c.T.total() != 3) fail(path, "key 'T' must be 3x1, got " + shape_of(c.T));
  if (c.R.total() != 3 && c.R.size() != cv::Size(3, 3))
    fail(path, "key 'R' must be 3x3 (or a 3x1 rotation vector), got " + shape_of(c.R));
  c.image_size = read_image_size(fs, path);
  return c;
}

}  // namespace

StereoCalibration read_calibration(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) fail(path, "cannot open file");
  const std::string cannot_parse = "cannot parse as OpenCV FileStorage YAML/XML";
  check_yaml_layout(path);
  cv::FileStorage fs;
  StereoCalibration c;
  // OpenCV's parser throws cv::Exception, and std::length_error for some malformed YAML
  // (`a: {b: 1, :}`); looking a key up in a document that is not a map throws cv::Exception.
  try {
    fs.open(path, cv::FileStorage::READ);
    if (!fs.isOpened()) fail(path, cannot_parse);
    c = read_keys(fs, path);
  } catch (const std::runtime_error&) {
    throw;  // already one of ours
  } catch (const cv::Exception& e) {
    fail(path, cannot_parse + ": " + e.err);
  } catch (const std::exception& e) {
    fail(path, cannot_parse + ": " + e.what());
  }
  normalise_shapes(c, path);
  c.source = path;
  const std::string problem = calibration_problem(c);
  if (!problem.empty()) fail(path, problem);
  return c;
}

void validate_calibration(const StereoCalibration& calibration, const std::string& what) {
  const std::string problem = calibration_problem(calibration);
  if (!problem.empty()) throw std::invalid_argument("calibration '" + what + "': " + problem);
}

void write_calibration(const std::string& path, const StereoCalibration& calibration) {
  validate_calibration(calibration, calibration.source.empty() ? path : calibration.source);
  const bool xml = std::filesystem::path(path).extension() == ".xml";
  cv::FileStorage fs(xml ? ".xml" : ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "K1" << calibration.K1 << "D1" << calibration.D1;
  fs << "K2" << calibration.K2 << "D2" << calibration.D2;
  fs << "R" << calibration.R << "T" << calibration.T;
  if (!calibration.image_size.empty()) {
    fs << "image_size"
       << "[" << calibration.image_size.width << calibration.image_size.height << "]";
  }
  const std::string text = fs.releaseAndGetString();
  write_binary_file_atomic(path, "calibration", text.data(), text.size());
}

bool is_rectified(const StereoCalibration& c) {
  if (!calibration_problem(c).empty()) return false;
  const auto near_zero = [](const cv::Mat& m) {
    return cv::norm(m, cv::NORM_INF) <= kRectifiedTolerance;
  };
  return cv::norm(c.R, cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF) <= kRectifiedTolerance &&
         near_zero(c.D1) && near_zero(c.D2) &&
         cv::norm(c.K1, c.K2, cv::NORM_INF) <= kRectifiedTolerance &&
         std::abs(c.T.at<double>(1)) <= kRectifiedTolerance &&
         std::abs(c.T.at<double>(2)) <= kRectifiedTolerance;
}

}  // namespace tistsl::stages
