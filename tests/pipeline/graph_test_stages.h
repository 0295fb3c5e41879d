// Small fake stages for the graph tests: a sequence of tiny frames, and stages that record what
// they see so that tests can check order, completeness and the frames in flight.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "stages/stage.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::testing {

// Frame i is 8x6, every pixel of both views = i; name "img<i>".
class TinySequence : public stages::StereoSequence {
 public:
  explicit TinySequence(std::size_t frames, std::size_t throw_at = SIZE_MAX)
      : frames_(frames), throw_at_(throw_at) {}
  const std::string& name() const override { return name_; }
  std::size_t size() const override { return frames_; }
  cv::Size image_size() const override { return {8, 6}; }
  stages::StereoFrame read(std::size_t i) override {
    if (i == throw_at_)
      throw std::runtime_error("tiny source: frame " + std::to_string(i) + " is unreadable");
    stages::StereoFrame f;
    f.sequence = name_;
    f.index = i;
    f.name = "img" + std::to_string(i);
    f.left = cv::Mat(6, 8, CV_8UC3, cv::Scalar::all(static_cast<double>(i)));
    f.right = f.left.clone();
    return f;
  }
  std::optional<stages::StereoGeometry> geometry() const override { return std::nullopt; }

 private:
  std::string name_ = "tiny";
  std::size_t frames_;
  std::size_t throw_at_;
};

inline float value_of(const stages::StereoFrame& f) { return f.left.at<cv::Vec3b>(0, 0)[0]; }

// Frames between the first stage after the limiter and the last sink.
struct InFlight {
  std::atomic<int> now{0};
  std::atomic<int> max{0};
  void enter() {
    const int n = ++now;
    int seen = max.load();
    while (n > seen && !max.compare_exchange_weak(seen, n)) {
    }
  }
  void leave() { --now; }
};

// A parallel transform that counts frames into flight (and can throw).
class EnterTransform : public stages::FrameTransformStage {
 public:
  explicit EnterTransform(InFlight& flight) : flight_(flight) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kParallel; }
  stages::StereoFrame process(const stages::StereoFrame& frame) override {
    flight_.enter();
    return frame;
  }

 private:
  InFlight& flight_;
};

// disparity = frame value + 0.5 + 100 * (frames seen since the last reset); temporal and serial;
// records the order of frames, sleeps a little so that frames pile up, throws on one frame.
class RecordingMatcher : public stages::MatcherStage {
 public:
  explicit RecordingMatcher(std::size_t throw_at = SIZE_MAX, int sleep_ms = 2)
      : throw_at_(throw_at), sleep_ms_(sleep_ms) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kSerial; }
  bool temporal() const override { return true; }
  void reset() override {
    seen_since_reset_ = 0;
    ++resets;
  }
  cv::Mat process(const stages::StereoFrame& frame) override {
    if (busy_.exchange(true)) throw std::logic_error("serial matcher called concurrently");
    std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    order.push_back(frame.index);
    busy_ = false;
    if (frame.index == throw_at_) {
      throw std::runtime_error("fake matcher: frame " + std::to_string(frame.index) + " is cursed");
    }
    const float d = value_of(frame) + 0.5f + 100.0f * static_cast<float>(seen_since_reset_++);
    return cv::Mat(frame.left.size(), CV_32FC1, cv::Scalar(d));
  }

  std::vector<std::size_t> order;
  int resets = 0;

 private:
  std::size_t throw_at_;
  int sleep_ms_;
  std::size_t seen_since_reset_ = 0;
  std::atomic<bool> busy_{false};
};

// A parallel post-process that doubles the disparity (and can throw).
class DoublePost : public stages::PostProcessStage {
 public:
  explicit DoublePost(std::size_t throw_at = SIZE_MAX) : throw_at_(throw_at) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kParallel; }
  stages::FrameResult process(const stages::FrameResult& r) override {
    if (r.frame.index == throw_at_) throw std::runtime_error("double post: frame 3 overflowed");
    stages::FrameResult out = r;
    out.disparity = r.disparity * 2.0;
    return out;
  }

 private:
  std::size_t throw_at_;
};

// The last, serial sink: records every result in the order it arrives and counts it out of flight.
class RecordingSink : public stages::SinkStage {
 public:
  explicit RecordingSink(InFlight& flight) : flight_(flight) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kSerial; }
  void consume(const stages::FrameResult& r) override {
    results.push_back(r);
    flight_.leave();
  }
  void finish() override { finished = true; }

  std::vector<stages::FrameResult> results;
  bool finished = false;

 private:
  InFlight& flight_;
};

}  // namespace tistsl::testing
