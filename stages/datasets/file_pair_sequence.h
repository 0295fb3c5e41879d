// A StereoSequence backed by a list of image files: what every dataset whose frames are file
// pairs (Middlebury, KITTI, Scene Flow, Hamlyn, SCARED keyframes) hands out.
//
// Each frame is a left and a right image path and, optionally, a ground-truth path with the
// decoder that turns it into disparity. Nothing is decoded at construction: which frames carry
// ground truth is known from the list alone (labelled()), so a dataset with thousands of frames
// opens in milliseconds. Images are read with read_bgr_image (stages/io/image_file.h):
// 8-bit BGR, alpha dropped, grey expanded, 16-bit scaled to 8 bits. Ground truth that the decoder
// returns with NaN, inf or values <= 0 reads as 0 (unknown).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stages/datasets/dataset.h"
#include "stages/geometry/rectification.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::stages {

// One frame as files.
struct FilePair {
  std::string name;       // frame name (output file stem)
  std::string left;       // left image path
  std::string right;      // right image path
  std::string disparity;  // ground-truth path handed to the reader; empty = no ground truth
};

// Decodes a ground-truth file into a CV_32FC1 left disparity (pixels) of the output frame size.
// Throws std::runtime_error naming the file and the rule when it cannot.
using DisparityReader = std::function<cv::Mat(const std::string& path)>;

struct FilePairOptions {
  DisparityReader read_disparity;          // required when any frame has a disparity path
  std::optional<StereoGeometry> geometry;  // rectified geometry, when known
  // When set, images are rectified on read (they must have the rectifier's size); ground truth
  // is taken to be in the rectified frame already.
  std::shared_ptr<const Rectifier> rectifier;
};

// Threading: not thread-safe (the image size is cached on first use); one thread per object.
class FilePairSequence final : public StereoSequence {
 public:
  // Throws std::invalid_argument naming the sequence when `frames` is empty, a frame lacks a
  // left or right path, or a frame has a disparity path but no reader is given.
  FilePairSequence(std::string name, std::vector<FilePair> frames, FilePairOptions options = {});

  const std::string& name() const override { return name_; }
  std::size_t size() const override { return frames_.size(); }
  // The rectifier's size, else the first left image's size (decoded once, on first call).
  cv::Size image_size() const override;
  // Throws std::out_of_range for i >= size(); std::runtime_error naming the file and the rule for
  // a missing or undecodable image, left and right of different sizes, a frame whose size differs
  // from image_size(), or ground truth of another type or size.
  StereoFrame read(std::size_t i) override;
  std::optional<StereoGeometry> geometry() const override { return options_.geometry; }

  // Indices of the frames that have a ground-truth path, increasing.
  std::vector<std::size_t> labelled() const;
  const FilePair& files(std::size_t i) const { return frames_.at(i); }

 private:
  std::string name_;
  std::vector<FilePair> frames_;
  FilePairOptions options_;
  mutable std::optional<cv::Size> size_;
};

// The sequence as a dataset entry, its labelled() indices attached.
DatasetSequence to_dataset_sequence(std::unique_ptr<FilePairSequence> sequence);

}  // namespace tistsl::stages
