#include "pipeline/inference_graph.h"

#include <tbb/flow_graph.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include "pipeline/graph_runner.h"

namespace tistsl::pipeline {

namespace flow = tbb::flow;
using detail::BranchPtr;
using detail::FramePtr;
using detail::GraphRunner;
using detail::WindowPtr;

namespace {

void validate(const InferenceStages& stages, const GraphOptions& options) {
  if (!stages.matcher.stage) throw std::invalid_argument("an inference graph needs a matcher");
  if (options.max_in_flight < 1) {
    throw std::invalid_argument("max frames in flight must be >= 1, got 0");
  }
  const auto present = [](const auto& list) {
    return std::all_of(list.begin(), list.end(), [](const auto& s) { return s.stage != nullptr; });
  };
  if (!present(stages.transforms) || !present(stages.post) || !present(stages.sinks)) {
    throw std::invalid_argument("an inference graph's stage list holds an empty stage");
  }
}

// The common start of both graphs: the source reads one frame at a time (decoders are
// stateful), the limiter bounds the frames in flight, the transforms run as they allow.
struct FrameInputs {
  flow::input_node<FramePtr> read;
  flow::limiter_node<FramePtr> limit;
  flow::function_node<FramePtr, FramePtr> transform;

  FrameInputs(flow::graph& graph, GraphRunner& run, const GraphOptions& options)
      : read(graph, [&run](tbb::flow_control& c) { return run.read(c); }),
        limit(graph, options.max_in_flight),
        transform(graph, run.transform_concurrency(),
                  [&run](const FramePtr& f) { return run.transform(f); }) {
    flow::make_edge(read, limit);
    flow::make_edge(limit, transform);
  }
};

// The common end: post-processes in frame order, the per-frame writers (distinct files: any
// number at once), then the ordered sinks (video, progress), one frame at a time, whose end frees
// a place at the limiter.
struct FrameOutputs {
  flow::sequencer_node<FramePtr> order_for_post;
  flow::function_node<FramePtr, FramePtr> post;
  flow::function_node<FramePtr, FramePtr> write;
  flow::sequencer_node<FramePtr> order_for_sinks;
  flow::function_node<FramePtr, flow::continue_msg> done;

  FrameOutputs(flow::graph& graph, GraphRunner& run, flow::limiter_node<FramePtr>& limit)
      : order_for_post(graph, &detail::position_of),
        post(graph, run.post_concurrency(), [&run](const FramePtr& f) { return run.post(f); }),
        write(graph, flow::unlimited, [&run](const FramePtr& f) { return run.write(f); }),
        order_for_sinks(graph, &detail::position_of),
        done(graph, flow::serial, [&run](const FramePtr& f) {
          run.finish_frame(f);
          return flow::continue_msg();
        }) {
    flow::make_edge(order_for_post, post);
    flow::make_edge(post, write);
    flow::make_edge(write, order_for_sinks);
    flow::make_edge(order_for_sinks, done);
    flow::make_edge(done, limit.decrementer());
  }
};

RunReport run_graph(GraphRunner& run, flow::graph& graph, FrameInputs& in) {
  run.begin();
  in.read.activate();
  run.wait(graph);
  return run.complete();
}

}  // namespace

RunReport run_online(stages::StereoSequence& source, InferenceStages& stages,
                     const GraphOptions& options) {
  validate(stages, options);
  tbb::task_group_context context;
  GraphRunner run(source, stages, options, context);
  flow::graph graph(context);

  FrameInputs in(graph, run, options);
  flow::sequencer_node<FramePtr> order_for_match(graph, &detail::position_of);
  // Serial for a temporal matcher (it carries the state of the frame before) or one model.
  flow::function_node<FramePtr, FramePtr> match(graph, run.matcher_concurrency(),
                                                [&](const FramePtr& f) { return run.match(f); });
  FrameOutputs outputs(graph, run, in.limit);
  flow::make_edge(in.transform, order_for_match);
  flow::make_edge(order_for_match, match);
  flow::make_edge(match, outputs.order_for_post);
  return run_graph(run, graph, in);
}

RunReport run_bidirectional(stages::StereoSequence& source, InferenceStages& stages,
                            const GraphOptions& options) {
  validate(stages, options);
  if (!stages.backward_matcher.stage) {
    throw std::invalid_argument("the bidirectional graph needs a second (backward) matcher");
  }
  if (options.window < 1 || options.max_in_flight < options.window) {
    throw std::invalid_argument(
        "bidirectional windows need 1 <= window <= max frames in flight, got "
        "window " +
        std::to_string(options.window) + " and " + std::to_string(options.max_in_flight) +
        " in flight");
  }
  using Pair = std::tuple<BranchPtr, BranchPtr>;
  using Frames = flow::multifunction_node<Pair, std::tuple<FramePtr>>;
  using Windows = flow::multifunction_node<FramePtr, std::tuple<WindowPtr>>;
  tbb::task_group_context context;
  GraphRunner run(source, stages, options, context);
  flow::graph graph(context);

  FrameInputs in(graph, run, options);
  flow::sequencer_node<FramePtr> order_for_window(graph, &detail::position_of);
  // Collects consecutive frames: one at a time, in order.
  Windows window(graph, flow::serial, [&](const FramePtr& f, Windows::output_ports_type& out) {
    if (WindowPtr w = run.collect(f)) std::get<0>(out).try_put(w);
  });
  // Each branch owns one model and walks a window in its time direction: serial.
  flow::function_node<WindowPtr, BranchPtr> forward(
      graph, flow::serial, [&](const WindowPtr& w) { return run.match_window(w, false); });
  flow::function_node<WindowPtr, BranchPtr> backward(
      graph, flow::serial, [&](const WindowPtr& w) { return run.match_window(w, true); });
  flow::join_node<Pair, flow::key_matching<std::size_t>> join(graph, &detail::window_of,
                                                              &detail::window_of);
  Frames st_cfm(graph, flow::unlimited, [&](const Pair& p, Frames::output_ports_type& out) {
    for (const FramePtr& f : run.st_cfm(std::get<0>(p), std::get<1>(p)))
      std::get<0>(out).try_put(f);
  });
  FrameOutputs outputs(graph, run, in.limit);
  flow::make_edge(in.transform, order_for_window);
  flow::make_edge(order_for_window, window);
  flow::make_edge(flow::output_port<0>(window), forward);
  flow::make_edge(flow::output_port<0>(window), backward);
  flow::make_edge(forward, flow::input_port<0>(join));
  flow::make_edge(backward, flow::input_port<1>(join));
  flow::make_edge(join, st_cfm);
  flow::make_edge(flow::output_port<0>(st_cfm), outputs.order_for_post);
  return run_graph(run, graph, in);
}

}  // namespace tistsl::pipeline
