#include "pipeline/v2v_training_graph.h"

#include <ATen/Parallel.h>
#include <tbb/flow_graph.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace tistsl::pipeline {

namespace {

namespace flow = tbb::flow;
using Clock = std::chrono::steady_clock;

// One step's batch on its way through the graph.
struct Clip {
  int64_t step = 0;
  stages::DrawnBatch drawn;
};
using ClipPtr = std::shared_ptr<const Clip>;

// "Step `step` may go on": sent by the EMA (to the teacher gate) and by log/checkpoint (to the
// student gate) of the step before.
struct Token {
  int64_t step = 0;
};

// One teacher branch's final disparities of a clip, one per frame.
struct Branch {
  int64_t key = 0;  // the join key: the step, unless a hook relabels it
  ClipPtr clip;
  std::vector<torch::Tensor> disparity;
};
using BranchPtr = std::shared_ptr<const Branch>;

struct Targets {
  ClipPtr clip;
  stages::TeacherTargets targets;
};
using TargetsPtr = std::shared_ptr<const Targets>;

struct Update {
  ClipPtr clip;
  stages::StepResult result;
};
using UpdatePtr = std::shared_ptr<const Update>;

using Gated = std::tuple<ClipPtr, Token>;
using BranchPair = std::tuple<BranchPtr, BranchPtr>;
using ReadyUpdate = std::tuple<TargetsPtr, Token>;

int64_t step_of_clip(const ClipPtr& clip) { return clip->step; }
int64_t step_of_token(const Token& token) { return token.step; }
int64_t key_of_branch(const BranchPtr& branch) { return branch->key; }
int64_t step_of_targets(const TargetsPtr& targets) { return targets->clip->step; }

// Sets the calling thread's LibTorch intra-op threads for a scope (OpenMP: per thread).
class IntraOpThreads {
 public:
  explicit IntraOpThreads(int threads) : previous_(at::get_num_threads()) {
    at::set_num_threads(threads);
  }
  ~IntraOpThreads() { at::set_num_threads(previous_); }
  IntraOpThreads(const IntraOpThreads&) = delete;
  IntraOpThreads& operator=(const IntraOpThreads&) = delete;

 private:
  int previous_;
};

// The node bodies. Each is safe to call as the graph does (serial nodes one call at a time);
// a body that throws records the first exception and cancels the graph's context.
class V2VRunner {
 public:
  V2VRunner(stages::TrainingSteps& steps, const V2VGraphOptions& options, int threads,
            tbb::task_group_context& context)
      : steps_(steps),
        trainer_(steps.trainer()),
        options_(options),
        threads_(threads),
        teachers_(teacher_threads(threads, !trainer_.options().no_stcfm)),
        context_(context),
        first_step_(trainer_.step_count()),
        next_step_(first_step_ + 1) {}

  int64_t first_step() const { return first_step_; }

  ClipPtr draw(tbb::flow_control& control) {
    if (next_step_ > steps_.stop_step()) {
      control.stop();
      return nullptr;
    }
    const int64_t step = next_step_++;
    return guarded([&] {
      const std::lock_guard<std::mutex> compute(compute_lock_);
      const IntraOpThreads threads(1);
      return hooked(V2VNode::kSource, step, [&] {
        auto clip = std::make_shared<Clip>();
        clip->step = step;
        clip->drawn = steps_.draw();
        return ClipPtr(clip);
      });
    });
  }

  BranchPtr teacher(const Gated& gated, V2VNode node) {
    const ClipPtr& clip = std::get<0>(gated);
    return guarded([&] {
      const bool forward = node == V2VNode::kTeacherForward;
      std::unique_lock<std::mutex> one_at_a_time(serial_teachers_, std::defer_lock);
      if (!teachers_.concurrent) one_at_a_time.lock();
      const std::shared_lock<std::shared_mutex> reading(teacher_lock_);
      const IntraOpThreads threads(forward ? teachers_.forward : teachers_.backward);
      return hooked(node, clip->step, [&] {
        auto branch = std::make_shared<Branch>();
        branch->key =
            options_.hooks.branch_key ? options_.hooks.branch_key(node, clip->step) : clip->step;
        branch->clip = clip;
        const stages::ClipBatch& clips = clip->drawn.batch.clips;
        const model::Mode mode = forward ? model::Mode::kForward : model::Mode::kBackward;
        branch->disparity = trainer_.teacher_predict(clips, mode);
        return BranchPtr(branch);
      });
    });
  }

  // `backward` is null with --no-stcfm.
  TargetsPtr targets(const BranchPtr& forward, const BranchPtr& backward) {
    return guarded([&] {
      if (backward && backward->clip != forward->clip) {
        throw std::logic_error("v2v graph: the join paired the FVP of step " +
                               std::to_string(forward->clip->step) + " with the BVP of step " +
                               std::to_string(backward->clip->step));
      }
      const std::lock_guard<std::mutex> compute(compute_lock_);
      const IntraOpThreads threads(threads_);
      return hooked(V2VNode::kTargets, forward->clip->step, [&] {
        auto targets = std::make_shared<Targets>();
        targets->clip = forward->clip;
        targets->targets = trainer_.v2v_targets(
            forward->disparity, backward ? backward->disparity : std::vector<torch::Tensor>{});
        return TargetsPtr(targets);
      });
    });
  }

  UpdatePtr student(const ReadyUpdate& ready) {
    const TargetsPtr& targets = std::get<0>(ready);
    return guarded([&] {
      const std::lock_guard<std::mutex> compute(compute_lock_);
      const IntraOpThreads threads(threads_);
      return hooked(V2VNode::kStudent, targets->clip->step, [&] {
        auto update = std::make_shared<Update>();
        update->clip = targets->clip;
        update->result = trainer_.student_update(targets->clip->drawn.batch, targets->targets);
        return UpdatePtr(update);
      });
    });
  }

  void ema(const UpdatePtr& update) {
    guarded([&] {
      const std::lock_guard<std::mutex> compute(compute_lock_);
      const std::unique_lock<std::shared_mutex> writing(teacher_lock_);
      const IntraOpThreads threads(threads_);
      hooked(V2VNode::kEma, update->clip->step, [&] { trainer_.update_teacher(); });
    });
  }

  void finish(const UpdatePtr& update) {
    guarded([&] {
      const std::lock_guard<std::mutex> compute(compute_lock_);
      const IntraOpThreads threads(1);
      hooked(V2VNode::kFinish, update->clip->step, [&] {
        const auto now = Clock::now();
        const double seconds = std::chrono::duration<double>(now - last_finish_).count();
        last_finish_ = now;
        steps_.finish_step(update->result, seconds, update->clip->drawn.rng_state);
        ++completed_;
      });
    });
  }

  void begin() { last_finish_ = Clock::now(); }

  // graph.wait_for_all(), then rethrows the first failure or reports missing steps.
  void wait(flow::graph& graph) {
    try {
      graph.wait_for_all();
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_lock_);
      if (!failure_) failure_ = std::current_exception();
    }
    if (failure_) std::rethrow_exception(failure_);
    const int64_t expected = steps_.stop_step() - first_step_;
    if (completed_ != expected) {
      throw std::runtime_error("v2v training graph: stopped after " + std::to_string(completed_) +
                               " of " + std::to_string(expected) + " steps (step " +
                               std::to_string(first_step_ + completed_ + 1) +
                               " never completed; its branches were not paired)");
    }
  }

 private:
  template <typename F>
  auto hooked(V2VNode node, int64_t step, F&& body) -> decltype(body()) {
    if (options_.hooks.on_node) options_.hooks.on_node(node, step, true);
    if constexpr (std::is_void_v<decltype(body())>) {
      body();
      if (options_.hooks.on_node) options_.hooks.on_node(node, step, false);
    } else {
      auto result = body();
      if (options_.hooks.on_node) options_.hooks.on_node(node, step, false);
      return result;
    }
  }

  template <typename F>
  auto guarded(F&& body) -> decltype(body()) {
    try {
      return body();
    } catch (...) {
      {
        const std::lock_guard<std::mutex> lock(failure_lock_);
        if (!failure_) failure_ = std::current_exception();
      }
      context_.cancel_group_execution();
      throw;
    }
  }

  stages::TrainingSteps& steps_;
  stages::Trainer& trainer_;
  const V2VGraphOptions& options_;
  int threads_;
  TeacherThreads teachers_;
  tbb::task_group_context& context_;
  int64_t first_step_;
  int64_t next_step_;  // draw() is serial (input_node)
  int64_t completed_ = 0;
  Clock::time_point last_finish_;

  std::shared_mutex teacher_lock_;  // teacher weights: passes shared, EMA exclusive
  std::mutex compute_lock_;         // source, targets, student, EMA, finish: one at a time
  std::mutex serial_teachers_;      // the passes one at a time when !teachers_.concurrent
  std::mutex failure_lock_;
  std::exception_ptr failure_;
};

void validate(stages::TrainingSteps& steps, const V2VGraphOptions& options) {
  if (steps.trainer().options().stage != stages::TrainingStage::kV2V) {
    throw std::invalid_argument("the v2v training graph runs --stage v2v only, got " +
                                stages::stage_name(steps.trainer().options().stage));
  }
  if (options.max_clips_in_flight < 1) {
    throw std::invalid_argument("max clips in flight must be >= 1, got 0");
  }
  if (options.threads < 0) {
    throw std::invalid_argument("v2v graph threads must be >= 0 (0 = the caller's), got " +
                                std::to_string(options.threads));
  }
}

}  // namespace

TeacherThreads teacher_threads(int threads, bool backward_branch) {
  TeacherThreads result;
  if (!backward_branch || threads < 2) {
    result.forward = result.backward = std::max(1, threads);
    return result;
  }
  const int shared = threads == 2 ? 2 : threads - 1;
  result.forward = (shared + 1) / 2;
  result.backward = shared / 2;
  result.concurrent = true;
  return result;
}

namespace {

// The nodes of one V2V graph, in step order: draw, gate on the previous EMA, teacher FVP (and
// BVP), ST-CFM, gate on the previous step's end, student update, EMA, finish.
struct V2VNodes {
  using Teacher = flow::function_node<Gated, BranchPtr>;
  using Ema = flow::multifunction_node<UpdatePtr, std::tuple<UpdatePtr, Token>>;
  using Finish = flow::multifunction_node<UpdatePtr, std::tuple<flow::continue_msg, Token>>;

  V2VNodes(flow::graph& graph, V2VRunner& run, const V2VGraphOptions& options)
      // Draws in step order from the run's generator (one at a time: the dataset is stateful).
      : source(graph, [&run](tbb::flow_control& c) { return run.draw(c); }),
        limit(graph, options.max_clips_in_flight),
        after_ema(graph, &step_of_clip, &step_of_token),
        // Each branch takes one step at a time (the gate admits one step anyway).
        forward(graph, flow::serial,
                [&run](const Gated& g) { return run.teacher(g, V2VNode::kTeacherForward); }),
        backward(graph, flow::serial,
                 [&run](const Gated& g) { return run.teacher(g, V2VNode::kTeacherBackward); }),
        by_clip(graph, &key_of_branch, &key_of_branch),
        // ST-CFM, student update, EMA and log run one step at a time, in step order.
        st_cfm(graph, flow::serial,
               [&run](const BranchPair& p) { return run.targets(std::get<0>(p), std::get<1>(p)); }),
        fvp_only(graph, flow::serial,
                 [&run](const BranchPtr& f) { return run.targets(f, nullptr); }),
        after_finish(graph, &step_of_targets, &step_of_token),
        student(graph, flow::serial, [&run](const ReadyUpdate& r) { return run.student(r); }),
        ema(graph, flow::serial,
            [&run](const UpdatePtr& u, Ema::output_ports_type& out) {
              run.ema(u);
              std::get<0>(out).try_put(u);
              std::get<1>(out).try_put(Token{u->clip->step + 1});
            }),
        finish(graph, flow::serial, [&run](const UpdatePtr& u, Finish::output_ports_type& out) {
          run.finish(u);
          std::get<0>(out).try_put(flow::continue_msg());
          std::get<1>(out).try_put(Token{u->clip->step + 1});
        }) {}

  // Without ST-CFM there is no BVP branch: the FVP teacher alone gives the targets.
  void connect(bool with_bvp) {
    flow::make_edge(source, limit);
    flow::make_edge(limit, flow::input_port<0>(after_ema));
    flow::make_edge(after_ema, forward);
    if (with_bvp) {
      flow::make_edge(after_ema, backward);
      flow::make_edge(forward, flow::input_port<0>(by_clip));
      flow::make_edge(backward, flow::input_port<1>(by_clip));
      flow::make_edge(by_clip, st_cfm);
      flow::make_edge(st_cfm, flow::input_port<0>(after_finish));
    } else {
      flow::make_edge(forward, fvp_only);
      flow::make_edge(fvp_only, flow::input_port<0>(after_finish));
    }
    flow::make_edge(after_finish, student);
    flow::make_edge(student, ema);
    flow::make_edge(flow::output_port<0>(ema), finish);
    flow::make_edge(flow::output_port<1>(ema), flow::input_port<1>(after_ema));
    flow::make_edge(flow::output_port<0>(finish), limit.decrementer());
    flow::make_edge(flow::output_port<1>(finish), flow::input_port<1>(after_finish));
  }

  flow::input_node<ClipPtr> source;
  flow::limiter_node<ClipPtr> limit;
  flow::join_node<Gated, flow::key_matching<int64_t>> after_ema;
  Teacher forward;
  Teacher backward;
  flow::join_node<BranchPair, flow::key_matching<int64_t>> by_clip;
  flow::function_node<BranchPair, TargetsPtr> st_cfm;
  flow::function_node<BranchPtr, TargetsPtr> fvp_only;
  flow::join_node<ReadyUpdate, flow::key_matching<int64_t>> after_finish;
  flow::function_node<ReadyUpdate, UpdatePtr> student;
  Ema ema;
  Finish finish;
};

}  // namespace

void run_v2v_graph(stages::TrainingSteps& steps, const V2VGraphOptions& options) {
  validate(steps, options);
  const int threads = options.threads > 0 ? options.threads : at::get_num_threads();
  const IntraOpThreads caller(threads);  // restores the caller's count (and the default) after
  tbb::task_group_context context;
  V2VRunner run(steps, options, threads, context);
  flow::graph graph(context);
  V2VNodes nodes(graph, run, options);
  nodes.connect(/*with_bvp=*/!steps.trainer().options().no_stcfm);
  run.begin();
  flow::input_port<1>(nodes.after_ema).try_put(Token{run.first_step() + 1});
  flow::input_port<1>(nodes.after_finish).try_put(Token{run.first_step() + 1});
  nodes.source.activate();
  run.wait(graph);
}

}  // namespace tistsl::pipeline
