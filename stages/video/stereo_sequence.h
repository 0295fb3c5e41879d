// The one type every way in produces: a stereo sequence of frames, read by index.
//
// Video directories (stages/video/), dataset adapters (stages/datasets/) and the synthetic
// generator (stages/synth/) all hand out StereoSequence objects, so the pipeline, training and
// evaluation never care where frames came from. Frames are rectified when the sequence says so
// (`rectified()`); a source with a calibration rectifies on read.
#pragma once

#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "stages/geometry/depth.h"

namespace tistsl::stages {

// One stereo frame. Images are BGR uint8 (alpha dropped, grey expanded) of one size.
struct StereoFrame {
  std::string sequence;   // name of the sequence it belongs to
  std::size_t index = 0;  // position in the sequence, 0-based, after frame range and stride
  std::string name;       // output file stem: the input frame's file stem, or "frame_%06d" (video)
  cv::Mat left;           // CV_8UC3 BGR
  cv::Mat right;          // CV_8UC3 BGR, same size
  cv::Mat disparity;      // optional ground truth: CV_32FC1 left disparity px, 0 = unknown
  cv::Mat flow;           // optional ground truth: CV_32FC2 forward flow to frame index+1, px
};

// A read-only sequence of stereo frames with random access.
// Threading: not thread-safe (video decoders are stateful); give each thread its own sequence or
// serialise reads. read() of a video-backed sequence is fastest in increasing index order.
class StereoSequence {
 public:
  virtual ~StereoSequence() = default;

  virtual const std::string& name() const = 0;
  virtual std::size_t size() const = 0;
  virtual cv::Size image_size() const = 0;  // size of the frames read() returns
  // Throws std::out_of_range for i >= size(); std::runtime_error naming the file and the rule
  // when a frame cannot be decoded.
  virtual StereoFrame read(std::size_t i) = 0;
  // The rectified geometry (focal length, baseline, Q) when known, for depth and run.json.
  virtual std::optional<StereoGeometry> geometry() const = 0;
};

using SequencePtr = std::unique_ptr<StereoSequence>;

// Frames [first, last) of a sequence taken every `stride`-th; last = 0 means the end.
struct FrameRange {
  std::size_t first = 0;   // first frame, 0-based
  std::size_t last = 0;    // one past the last frame; 0 = to the end
  std::size_t stride = 1;  // take every stride-th frame, >= 1
};

}  // namespace tistsl::stages
