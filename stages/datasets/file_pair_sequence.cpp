#include "stages/datasets/file_pair_sequence.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "stages/io/image_file.h"
#include "stages/io/size_text.h"

namespace tistsl::stages {

namespace {

// NaN, inf and non-positive values are unknown: 0 (ARCHITECTURE.md section 2).
void clean_ground_truth(cv::Mat& disparity) {
  for (int y = 0; y < disparity.rows; ++y) {
    float* row = disparity.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      if (!std::isfinite(row[x]) || row[x] <= 0.0f) row[x] = 0.0f;
    }
  }
}

}  // namespace

FilePairSequence::FilePairSequence(std::string name, std::vector<FilePair> frames,
                                   FilePairOptions options)
    : name_(std::move(name)), frames_(std::move(frames)), options_(std::move(options)) {
  const std::string what = "sequence '" + name_ + "': ";
  if (frames_.empty()) throw std::invalid_argument(what + "has no frames");
  for (const FilePair& frame : frames_) {
    if (frame.left.empty() || frame.right.empty()) {
      throw std::invalid_argument(what + "frame '" + frame.name + "' lacks a left or right path");
    }
    if (!frame.disparity.empty() && !options_.read_disparity) {
      throw std::invalid_argument(what + "frame '" + frame.name +
                                  "' has ground truth but no disparity reader is given");
    }
  }
}

cv::Size FilePairSequence::image_size() const {
  if (options_.rectifier) return options_.rectifier->size();
  if (!size_) size_ = read_bgr_image(frames_.front().left).size();
  return *size_;
}

StereoFrame FilePairSequence::read(std::size_t i) {
  if (i >= frames_.size()) {
    throw std::out_of_range("sequence '" + name_ + "': frame " + std::to_string(i) +
                            " out of range (size " + std::to_string(frames_.size()) + ")");
  }
  const FilePair& files = frames_[i];
  StereoFrame frame;
  frame.sequence = name_;
  frame.index = i;
  frame.name = files.name;
  frame.left = read_bgr_image(files.left);
  frame.right = read_bgr_image(files.right);
  if (frame.left.size() != frame.right.size()) {
    throw std::runtime_error("image '" + files.right + "': is " + size_text(frame.right.size()) +
                             " but the left image '" + files.left + "' is " +
                             size_text(frame.left.size()));
  }
  if (frame.left.size() != image_size()) {
    throw std::runtime_error("image '" + files.left + "': is " + size_text(frame.left.size()) +
                             " but sequence '" + name_ + "' is " + size_text(image_size()));
  }
  if (options_.rectifier) {
    cv::Mat left, right;
    options_.rectifier->rectify(frame.left, frame.right, left, right);
    frame.left = left;
    frame.right = right;
  }
  if (!files.disparity.empty()) {
    frame.disparity = options_.read_disparity(files.disparity);
    if (frame.disparity.type() != CV_32FC1 || frame.disparity.size() != frame.left.size()) {
      throw std::runtime_error("ground truth '" + files.disparity + "': must be a CV_32FC1 " +
                               size_text(frame.left.size()) + " disparity, got " +
                               cv::typeToString(frame.disparity.type()) + " " +
                               size_text(frame.disparity.size()));
    }
    clean_ground_truth(frame.disparity);
  }
  return frame;
}

std::vector<std::size_t> FilePairSequence::labelled() const {
  std::vector<std::size_t> indices;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (!frames_[i].disparity.empty()) indices.push_back(i);
  }
  return indices;
}

DatasetSequence to_dataset_sequence(std::unique_ptr<FilePairSequence> sequence) {
  DatasetSequence entry;
  entry.labelled = sequence->labelled();
  entry.sequence = std::move(sequence);
  return entry;
}

}  // namespace tistsl::stages
