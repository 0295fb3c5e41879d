#include "stages/eval/eval_inputs.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/core/check.hpp>
#include <stdexcept>

#include "stages/io/binary_file.h"
#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "stages/video/image_sequence.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

const std::vector<std::string> kDisparityExtensions = {".pfm", ".png", ".tif", ".tiff"};
const std::vector<std::string> kFlowExtensions = {".flo"};
const std::vector<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".bmp",
                                                   ".ppm", ".tif", ".tiff"};
const std::vector<std::string> kConfidenceExtensions = {".png", ".pfm"};

namespace {

std::string lower_extension(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

bool matches(const fs::directory_entry& entry, const std::vector<std::string>& extensions) {
  if (!entry.is_regular_file() || entry.path().filename().string().front() == '.') return false;
  return std::find(extensions.begin(), extensions.end(), lower_extension(entry.path())) !=
         extensions.end();
}

std::vector<std::string> matching_files(const fs::path& folder,
                                        const std::vector<std::string>& extensions) {
  std::vector<std::string> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (matches(entry, extensions)) files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return natural_less(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  return files;
}

[[noreturn]] void confidence_error(const std::string& path, const std::string& rule) {
  throw std::runtime_error("confidence '" + path + "': " + rule);
}

// The values of a float confidence map must already be W: a NaN or a logit would skew the AUROC
// silently.
void require_unit_interval(const cv::Mat& confidence, const std::string& path) {
  for (int y = 0; y < confidence.rows; ++y) {
    const float* w = confidence.ptr<float>(y);
    for (int x = 0; x < confidence.cols; ++x) {
      if (w[x] >= 0.0f && w[x] <= 1.0f) continue;  // NaN fails too
      confidence_error(path, "values must be finite and within [0, 1], got " +
                                 std::to_string(w[x]) + " at (" + std::to_string(x) + ", " +
                                 std::to_string(y) + ")");
    }
  }
}

// v / top in double, rounded once to float: the top level reads as exactly 1 (convertTo's float
// scale may land just above it, which the [0, 1] rule would reject).
template <typename T>
cv::Mat unit_interval(const cv::Mat& raw, double top) {
  cv::Mat confidence(raw.size(), CV_32FC1);
  for (int y = 0; y < raw.rows; ++y) {
    const T* v = raw.ptr<T>(y);
    float* w = confidence.ptr<float>(y);
    for (int x = 0; x < raw.cols; ++x) w[x] = static_cast<float>(v[x] / top);
  }
  return confidence;
}

cv::Mat read_confidence_png(const std::string& path) {
  const cv::Mat raw = decode_image(read_binary_file(path, "confidence"), path, "confidence");
  if (raw.channels() != 1) {
    confidence_error(path, "must have 1 channel, has " + std::to_string(raw.channels()));
  }
  if (raw.depth() != CV_8U && raw.depth() != CV_16U) {
    confidence_error(
        path, std::string("must hold 8- or 16-bit samples, got ") + cv::depthToString(raw.depth()));
  }
  if (raw.depth() == CV_8U) return unit_interval<uint8_t>(raw, 255.0);
  return unit_interval<uint16_t>(raw, 65535.0);
}

std::string join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : " ") + item;
  return joined;
}

}  // namespace

std::vector<FileSequence> list_file_sequences(const std::string& folder,
                                              const std::vector<std::string>& extensions,
                                              const std::string& what) {
  const std::string prefix = what + " folder '" + folder + "': ";
  std::error_code error;
  if (!fs::is_directory(folder, error)) throw std::runtime_error(prefix + "not a folder");
  const fs::path root = fs::path(folder).lexically_normal();
  std::vector<std::string> direct = matching_files(root, extensions);
  if (!direct.empty()) {
    const std::string name = (root.has_filename() ? root : root.parent_path()).filename().string();
    return {{name, direct, true}};
  }
  std::vector<FileSequence> sequences;
  for (const fs::directory_entry& entry : fs::directory_iterator(root)) {
    if (!entry.is_directory() || entry.path().filename().string().front() == '.') continue;
    std::vector<std::string> files = matching_files(entry.path(), extensions);
    if (!files.empty()) sequences.push_back({entry.path().filename().string(), files, false});
  }
  if (sequences.empty()) {
    throw std::runtime_error(prefix + "holds no " + join(extensions) +
                             " files, directly or in sub-folders");
  }
  std::sort(sequences.begin(), sequences.end(), [](const FileSequence& a, const FileSequence& b) {
    return natural_less(a.name, b.name);
  });
  return sequences;
}

cv::Mat read_disparity_file(const std::string& path) {
  const std::string extension = lower_extension(path);
  cv::Mat disparity;
  if (extension == ".pfm") {
    disparity = read_pfm(path);
  } else if (extension == ".png") {
    disparity = read_png16_disparity(path);
  } else if (extension == ".tif" || extension == ".tiff") {
    disparity = read_float_tiff(path);
  } else {
    throw std::runtime_error("disparity '" + path + "': extension must be .pfm, .png or .tiff");
  }
  if (disparity.channels() != 1) {
    throw std::runtime_error("disparity '" + path + "': must have 1 channel, has " +
                             std::to_string(disparity.channels()));
  }
  return disparity;
}

cv::Mat read_confidence_file(const std::string& path) {
  const std::string extension = lower_extension(path);
  if (extension == ".png") return read_confidence_png(path);
  if (extension != ".pfm") confidence_error(path, "extension must be .png or .pfm");
  const cv::Mat confidence = read_pfm(path);
  if (confidence.channels() != 1) {
    confidence_error(path, "must have 1 channel, has " + std::to_string(confidence.channels()));
  }
  require_unit_interval(confidence, path);
  return confidence;
}

}  // namespace tistsl::stages
