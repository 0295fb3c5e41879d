// The node bodies of the inference graphs (pipeline/inference_graph.h): messages, stage calls
// with their timings, the first failure and the stages' lifecycle. Internal to pipeline/.
#pragma once

#include <tbb/flow_graph.h>
#include <tbb/task_group.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <exception>
#include <memory>
#include <mutex>
#include <vector>

#include "pipeline/inference_graph.h"

namespace tistsl::pipeline::detail {

// One frame on its way through a graph. `position` is its place in the run (0, 1, ...), the key
// of every sequencer.
struct Message {
  std::size_t position = 0;
  stages::FrameResult result;
};
using FramePtr = std::shared_ptr<Message>;

// Consecutive frames of the offline graph; `id` = first position / window size.
struct Window {
  std::size_t id = 0;
  std::vector<FramePtr> frames;
};
using WindowPtr = std::shared_ptr<const Window>;

// One branch's disparities of a window, in frame order.
struct Branch {
  std::size_t id = 0;
  WindowPtr window;
  std::vector<cv::Mat> disparity;
};
using BranchPtr = std::shared_ptr<const Branch>;

inline std::size_t position_of(const FramePtr& frame) { return frame->position; }
inline std::size_t window_of(const BranchPtr& branch) { return branch->id; }

// Every body is safe to call as the graph does: parallel bodies concurrently, serial ones one at
// a time. A body that throws records the first exception and cancels `context`.
class GraphRunner {
 public:
  GraphRunner(stages::StereoSequence& source, InferenceStages& stages, const GraphOptions& options,
              tbb::task_group_context& context);

  // Node concurrency: tbb::flow::serial when any stage of the node is kSerial.
  std::size_t transform_concurrency() const;
  std::size_t matcher_concurrency() const;
  std::size_t post_concurrency() const;

  FramePtr read(tbb::flow_control& control);
  FramePtr transform(const FramePtr& frame);
  FramePtr match(const FramePtr& frame);
  WindowPtr collect(const FramePtr& frame);  // the window once complete, else nullptr
  BranchPtr match_window(const WindowPtr& window, bool backward);
  std::vector<FramePtr> st_cfm(const BranchPtr& forward, const BranchPtr& backward);
  FramePtr post(const FramePtr& frame);
  FramePtr write(const FramePtr& frame);     // the kParallel sinks
  void finish_frame(const FramePtr& frame);  // the kSerial sinks, in frame order

  // begin() every stage; before the graph runs.
  void begin();
  // graph.wait_for_all(), then rethrows the first failure.
  void wait(tbb::flow::graph& graph);
  // finish() every stage in data-flow order and the report.
  RunReport complete();

 private:
  template <typename F>
  auto timed(std::size_t slot, F&& body) -> decltype(body());
  std::size_t add_slot(const std::string& name, const std::string& kind);

  stages::StereoSequence& source_;
  InferenceStages& stages_;
  GraphOptions options_;
  tbb::task_group_context& context_;
  std::size_t frames_ = 0;
  std::size_t next_ = 0;  // next position to read

  std::vector<StageTiming> timings_;
  std::vector<std::unique_ptr<std::mutex>> timing_locks_;
  std::size_t source_slot_ = 0, transform_slot_ = 0, matcher_slot_ = 0, backward_slot_ = 0,
              st_cfm_slot_ = 0, post_slot_ = 0, sink_slot_ = 0;
  std::vector<stages::SinkStage*> parallel_sinks_, serial_sinks_;
  std::vector<std::size_t> parallel_sink_slots_, serial_sink_slots_;

  std::vector<FramePtr> pending_window_;  // collect(): frames of the window being filled

  std::atomic<std::size_t> in_flight_{0};
  std::atomic<std::size_t> max_in_flight_{0};
  std::size_t completed_ = 0;  // finish_frame is serial

  std::mutex failure_lock_;
  std::exception_ptr failure_;
  std::chrono::steady_clock::time_point start_;
  double seconds_ = 0.0;
};

}  // namespace tistsl::pipeline::detail
