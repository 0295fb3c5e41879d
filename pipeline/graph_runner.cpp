#include "pipeline/graph_runner.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tistsl::pipeline::detail {

namespace {

using Clock = std::chrono::steady_clock;

template <typename T>
std::size_t concurrency_of(const std::vector<NamedStage<T>>& list) {
  for (const auto& named : list) {
    if (named.stage->concurrency() == stages::Concurrency::kSerial) return tbb::flow::serial;
  }
  return tbb::flow::unlimited;
}

// A matcher (a plugin's, say) must return one CV_32FC1 disparity of the frame's size.
cv::Mat checked(cv::Mat disparity, const std::string& matcher, const stages::StereoFrame& frame) {
  if (disparity.type() != CV_32FC1 || disparity.size() != frame.left.size()) {
    throw std::runtime_error("matcher '" + matcher + "' returned a " +
                             std::to_string(disparity.cols) + "x" + std::to_string(disparity.rows) +
                             " map of type " + std::to_string(disparity.type()) + " for frame '" +
                             frame.name + "'; it must return CV_32FC1 of the frame's size");
  }
  return disparity;
}

template <typename T>
void finish_all(std::vector<NamedStage<T>>& list) {
  for (auto& named : list) named.stage->finish();
}

}  // namespace

GraphRunner::GraphRunner(stages::StereoSequence& source, InferenceStages& stages,
                         const GraphOptions& options, tbb::task_group_context& context)
    : source_(source), stages_(stages), options_(options), context_(context) {
  frames_ = source.size();
  source_slot_ = add_slot("source", stages::kind_name(stages::StageKind::kSource));
  transform_slot_ = timings_.size();
  for (const auto& t : stages.transforms) add_slot(t.name, "transform");
  matcher_slot_ = add_slot(stages.matcher.name, "matcher");
  backward_slot_ = stages.backward_matcher.stage
                       ? add_slot(stages.backward_matcher.name + " (backward)", "matcher")
                       : matcher_slot_;
  st_cfm_slot_ = stages.backward_matcher.stage ? add_slot("st-cfm", "graph") : matcher_slot_;
  post_slot_ = timings_.size();
  for (const auto& p : stages.post) add_slot(p.name, "post-process");
  for (const auto& s : stages.sinks) {
    const bool serial = s.stage->concurrency() == stages::Concurrency::kSerial;
    (serial ? serial_sinks_ : parallel_sinks_).push_back(s.stage.get());
    (serial ? serial_sink_slots_ : parallel_sink_slots_).push_back(add_slot(s.name, "sink"));
  }
}

std::size_t GraphRunner::add_slot(const std::string& name, const std::string& kind) {
  timings_.push_back({name, kind, {}});
  timing_locks_.push_back(std::make_unique<std::mutex>());
  return timings_.size() - 1;
}

template <typename F>
auto GraphRunner::timed(std::size_t slot, F&& body) -> decltype(body()) {
  const auto start = Clock::now();
  try {
    if constexpr (std::is_void_v<decltype(body())>) {
      body();
      const std::lock_guard<std::mutex> lock(*timing_locks_[slot]);
      timings_[slot].seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    } else {
      auto result = body();
      const std::lock_guard<std::mutex> lock(*timing_locks_[slot]);
      timings_[slot].seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      return result;
    }
  } catch (...) {
    {
      const std::lock_guard<std::mutex> lock(failure_lock_);
      if (!failure_) failure_ = std::current_exception();
    }
    context_.cancel_group_execution();
    throw;
  }
}

std::size_t GraphRunner::transform_concurrency() const {
  return concurrency_of(stages_.transforms);
}

std::size_t GraphRunner::matcher_concurrency() const {
  return stages_.matcher.stage->concurrency() == stages::Concurrency::kSerial
             ? tbb::flow::serial
             : tbb::flow::unlimited;
}

std::size_t GraphRunner::post_concurrency() const { return concurrency_of(stages_.post); }

FramePtr GraphRunner::read(tbb::flow_control& control) {
  if (next_ >= frames_) {
    control.stop();
    return nullptr;
  }
  auto message = std::make_shared<Message>();
  message->position = next_;
  message->result.frame = timed(source_slot_, [&] { return source_.read(next_); });
  ++next_;
  return message;
}

FramePtr GraphRunner::transform(const FramePtr& frame) {
  const std::size_t now = ++in_flight_;
  std::size_t seen = max_in_flight_.load();
  while (now > seen && !max_in_flight_.compare_exchange_weak(seen, now)) {
  }
  for (std::size_t i = 0; i < stages_.transforms.size(); ++i) {
    auto& stage = *stages_.transforms[i].stage;
    frame->result.frame =
        timed(transform_slot_ + i, [&] { return stage.process(frame->result.frame); });
  }
  return frame;
}

FramePtr GraphRunner::match(const FramePtr& frame) {
  auto& matcher = *stages_.matcher.stage;
  frame->result.disparity = timed(matcher_slot_, [&] {
    return checked(matcher.process(frame->result.frame), stages_.matcher.name, frame->result.frame);
  });
  return frame;
}

WindowPtr GraphRunner::collect(const FramePtr& frame) {
  pending_window_.push_back(frame);
  if (pending_window_.size() < options_.window && frame->position + 1 < frames_) return nullptr;
  auto window = std::make_shared<Window>();
  window->id = pending_window_.front()->position / options_.window;
  window->frames.swap(pending_window_);
  return window;
}

BranchPtr GraphRunner::match_window(const WindowPtr& window, bool backward) {
  auto& matcher = backward ? *stages_.backward_matcher.stage : *stages_.matcher.stage;
  const std::size_t slot = backward ? backward_slot_ : matcher_slot_;
  auto branch = std::make_shared<Branch>();
  branch->id = window->id;
  branch->window = window;
  const std::size_t count = window->frames.size();
  branch->disparity.resize(count);
  matcher.reset();  // windows are independent: FVP starts afresh, BVP from the window's end
  for (std::size_t step = 0; step < count; ++step) {
    const std::size_t t = backward ? count - 1 - step : step;
    const stages::StereoFrame& frame = window->frames[t]->result.frame;
    branch->disparity[t] =
        timed(slot, [&] { return checked(matcher.process(frame), stages_.matcher.name, frame); });
  }
  return branch;
}

std::vector<FramePtr> GraphRunner::st_cfm(const BranchPtr& forward, const BranchPtr& backward) {
  std::vector<FramePtr> frames = forward->window->frames;
  for (std::size_t t = 0; t < frames.size(); ++t) {
    stages::FrameResult& result = frames[t]->result;
    result.disparity = forward->disparity[t];
    result.confidence = timed(st_cfm_slot_, [&] {
      return stages::st_cfm_confidence(forward->disparity[t], backward->disparity[t],
                                       options_.st_cfm);
    });
  }
  return frames;
}

FramePtr GraphRunner::post(const FramePtr& frame) {
  for (std::size_t i = 0; i < stages_.post.size(); ++i) {
    auto& stage = *stages_.post[i].stage;
    frame->result = timed(post_slot_ + i, [&] { return stage.process(frame->result); });
  }
  return frame;
}

FramePtr GraphRunner::write(const FramePtr& frame) {
  for (std::size_t i = 0; i < parallel_sinks_.size(); ++i) {
    timed(parallel_sink_slots_[i], [&] { parallel_sinks_[i]->consume(frame->result); });
  }
  return frame;
}

void GraphRunner::finish_frame(const FramePtr& frame) {
  for (std::size_t i = 0; i < serial_sinks_.size(); ++i) {
    timed(serial_sink_slots_[i], [&] { serial_sinks_[i]->consume(frame->result); });
  }
  ++completed_;
  --in_flight_;
}

void GraphRunner::begin() {
  stages::SequenceInfo info{source_.name(), frames_, source_.image_size(), source_.geometry()};
  for (auto& t : stages_.transforms) t.stage->begin(info);
  stages_.matcher.stage->begin(info);
  if (stages_.backward_matcher.stage) stages_.backward_matcher.stage->begin(info);
  for (auto& p : stages_.post) p.stage->begin(info);
  for (auto& s : stages_.sinks) s.stage->begin(info);
  start_ = Clock::now();
}

void GraphRunner::wait(tbb::flow::graph& graph) {
  try {
    graph.wait_for_all();
  } catch (...) {
    const std::lock_guard<std::mutex> lock(failure_lock_);
    if (!failure_) failure_ = std::current_exception();
  }
  seconds_ = std::chrono::duration<double>(Clock::now() - start_).count();
  if (failure_) std::rethrow_exception(failure_);
  if (completed_ != frames_) {
    throw std::runtime_error("sequence '" + source_.name() + "': the graph stopped after " +
                             std::to_string(completed_) + " of " + std::to_string(frames_) +
                             " frames");
  }
}

RunReport GraphRunner::complete() {
  finish_all(stages_.transforms);
  stages_.matcher.stage->finish();
  if (stages_.backward_matcher.stage) stages_.backward_matcher.stage->finish();
  finish_all(stages_.post);
  finish_all(stages_.sinks);
  RunReport report;
  report.frames = completed_;
  report.seconds = seconds_;
  report.max_in_flight = max_in_flight_.load();
  report.stages = timings_;
  return report;
}

}  // namespace tistsl::pipeline::detail
