// The stage interface: the small steps that pipeline graphs (pipeline/) are built from.
//
// A stage is plain C++ that knows nothing of oneTBB. Kinds (ARCHITECTURE.md section 5):
//   source           a StereoSequence (stages/video/stereo_sequence.h): frames by index
//   frame transform  StereoFrame -> StereoFrame (e.g. a crop or a colour correction)
//   matcher          rectified StereoFrame -> CV_32FC1 left disparity (px, 0 = unknown)
//   post-process     FrameResult -> FrameResult (adds or replaces depth, confidence, vis, ...)
//   sink             consumes FrameResults (file writers, video, progress)
//
// Lifecycle, the same for every kind: begin(sequence) once before the first frame, then
// process()/consume() once per frame, then finish() once after the last frame when the run
// succeeded. begin() and finish() are never concurrent with anything else on the stage. When a
// run fails, finish() is not called and the stage is destroyed: a sink must then leave nothing
// half-written under a final name.
//
// Threading: each stage states its concurrency(). kSerial: the graph makes one call at a time
// and in frame order, so the stage may keep state from frame to frame. kParallel: the graph may
// make any number of concurrent calls in any order.
//
// This header (and StageOptions) is header-only so that plugins compiled against it need
// nothing but OpenCV.
#pragma once

#include <cstddef>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "stages/geometry/depth.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::stages {

enum class StageKind { kSource, kFrameTransform, kMatcher, kPostProcess, kSink };

enum class Concurrency {
  kSerial,    // one call at a time, in frame order; the stage may keep state between frames
  kParallel,  // concurrent calls in any order; the stage keeps no state between frames
};

// "source", "transform", "matcher", "post-process", "sink".
inline const char* kind_name(StageKind kind) {
  switch (kind) {
    case StageKind::kSource:
      return "source";
    case StageKind::kFrameTransform:
      return "transform";
    case StageKind::kMatcher:
      return "matcher";
    case StageKind::kPostProcess:
      return "post-process";
    case StageKind::kSink:
      return "sink";
  }
  return "unknown";
}

// Named settings handed to stage factories ("iters" -> "12"), filled from the command line.
// Typed getters throw std::invalid_argument("stage option 'KEY' must be ..., got 'VALUE'").
class StageOptions {
 public:
  StageOptions() = default;
  StageOptions(std::initializer_list<std::pair<const std::string, std::string>> values)
      : values_(values) {}

  void set(const std::string& key, const std::string& value) { values_[key] = value; }
  bool contains(const std::string& key) const { return values_.count(key) > 0; }
  const std::map<std::string, std::string>& values() const { return values_; }

  std::string get(const std::string& key, const std::string& fallback = "") const {
    const auto it = values_.find(key);
    return it == values_.end() ? fallback : it->second;
  }
  long long get_int(const std::string& key, long long fallback) const {
    if (!contains(key)) return fallback;
    return parse<long long>(key, "an integer",
                            [](const std::string& s, size_t* end) { return std::stoll(s, end); });
  }
  double get_double(const std::string& key, double fallback) const {
    if (!contains(key)) return fallback;
    return parse<double>(key, "a number",
                         [](const std::string& s, size_t* end) { return std::stod(s, end); });
  }
  bool get_bool(const std::string& key, bool fallback) const {
    if (!contains(key)) return fallback;
    const std::string value = get(key);
    if (value == "1" || value == "true" || value == "yes" || value == "on") return true;
    if (value == "0" || value == "false" || value == "no" || value == "off") return false;
    throw std::invalid_argument("stage option '" + key + "' must be true or false, got '" + value +
                                "'");
  }

 private:
  template <typename T, typename F>
  T parse(const std::string& key, const char* what, F convert) const {
    const std::string value = get(key);
    try {
      size_t end = 0;
      const T result = convert(value, &end);
      if (end == value.size()) return result;
    } catch (const std::exception&) {
    }
    throw std::invalid_argument("stage option '" + key + "' must be " + what + ", got '" + value +
                                "'");
  }

  std::map<std::string, std::string> values_;
};

// What stages learn about the sequence before its first frame.
struct SequenceInfo {
  std::string name;                        // the sequence's name (outputs do not use it per frame)
  std::size_t frames = 0;                  // frames the run will process
  cv::Size image_size;                     // size of every frame
  std::optional<StereoGeometry> geometry;  // rectified geometry when calibrated
};

// A matched frame on its way to the post-processes and sinks. Empty matrices mean "not made".
struct FrameResult {
  StereoFrame frame;   // the rectified input, with its ground truth when present
  cv::Mat disparity;   // CV_32FC1 left disparity, px, 0 = unknown
  cv::Mat confidence;  // CV_32FC1 in [0, 1] (bidirectional ST-CFM)
  cv::Mat depth;       // CV_32FC1 depth in the geometry's units, 0 = unknown (calibrated input)
  cv::Mat vis;         // CV_8UC3 BGR picture: left | disparity | confidence
};

// The lifecycle and the threading promise shared by every kind (see the top of this file).
class Stage {
 public:
  virtual ~Stage() = default;
  virtual Concurrency concurrency() const = 0;
  virtual void begin(const SequenceInfo& sequence) {}
  virtual void finish() {}
};

class FrameTransformStage : public Stage {
 public:
  virtual StereoFrame process(const StereoFrame& frame) = 0;
};

// Rectified pair -> disparity of the left image. A temporal() matcher fuses each frame with the
// one it saw before, since begin() or the last reset(): graphs feed it frames in increasing index
// order (FVP) or, in the backward branch of the bidirectional graph, a window in decreasing order
// (BVP), calling reset() before each window. Temporal matchers are kSerial.
class MatcherStage : public Stage {
 public:
  virtual cv::Mat process(const StereoFrame& frame) = 0;  // CV_32FC1, frame size, px
  virtual bool temporal() const { return false; }
  virtual void reset() {}
  // One line for logs and run.json: what runs and with which weights.
  virtual std::string summary() const { return ""; }
};

class PostProcessStage : public Stage {
 public:
  virtual FrameResult process(const FrameResult& result) = 0;
};

class SinkStage : public Stage {
 public:
  virtual void consume(const FrameResult& result) = 0;
};

}  // namespace tistsl::stages
