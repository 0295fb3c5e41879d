// The V2V training step loop as a oneTBB flow graph (ARCHITECTURE.md section 5, "train V2V"):
//
//   clip source -> limit -> gate(step, EMA of step - 1) +-> teacher FVP --+
//                                                        +-> teacher BVP --+-> join(step)
//     -> ST-CFM targets -> gate(step, finish of step - 1) -> student update -> EMA
//     -> log/checkpoint -> limit
//
// Semantics equal the sequential loop (stages/training/train_run.h, run_sequential_steps): the
// source draws the batches in step order from the run's generator (one at a time), and may run
// up to `max_clips_in_flight` steps ahead; the teacher passes of step k start only after the EMA
// of step k - 1, and the student update of step k only after step k - 1 was logged and
// checkpointed, so every step sees exactly the weights the sequential loop gives it. Both gates
// and the branch join are keyed join_nodes on the step number. With --no-stcfm there is no BVP
// branch.
//
// Locks: teacher passes hold a std::shared_mutex shared, the EMA holds it exclusively, so a pass
// never reads half-updated weights. The source, ST-CFM, student update, EMA and log/checkpoint
// hold one compute mutex, one at a time (the source never draws while the student uses every
// core).
//
// Threads (N = options.threads, else the caller's at::get_num_threads()): with LibTorch's OpenMP
// backend at::set_num_threads sets the intra-op team of the calling thread only (it also stores a
// process-wide default that threads which never set their own start from), so each node sets
// its own count on entry and restores it on exit. The two teacher passes run concurrently with
// ceil(N'/2) (FVP) and floor(N'/2) (BVP) threads, N' = N for N = 2 (oneTBB, capped at N by the
// ThreadBudget, then has no thread left for a third node) and N - 1 for N >= 3 (one core left
// for the source or the log node, which run single-threaded); with N = 1 they run one after the
// other. ST-CFM, student update and EMA use N threads and never overlap a teacher pass.
//
// Determinism: a run is bit-identical to the sequential loop whose passes use the same thread
// counts (with N = 1, the sequential loop itself). LibTorch's CPU results change in the last bits
// with the intra-op thread count, so with N >= 2 (teachers on N/2 threads here, on N there) the
// two engines agree only to rounding, which AdamW's normalisation amplifies for gradients near 0
// (measured, 3 tiny steps at lr 1e-3: weights differ by up to 1.5e-3). A resumed run continues
// bit-identically under the same engine and --threads.
//
// The first exception thrown in any node cancels the graph and is rethrown by run_v2v_graph
// unchanged, after the running nodes have returned. Blocks the caller.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

#include "stages/training/train_run.h"

namespace tistsl::pipeline {

// The graph's nodes, as the hooks name them.
enum class V2VNode {
  kSource,
  kTeacherForward,
  kTeacherBackward,
  kTargets,
  kStudent,
  kEma,
  kFinish
};

// Instrumentation for tests and benchmarks; every member may be left empty.
struct V2VGraphHooks {
  // Called on entering (enter = true) and leaving a node body, on the node's thread, inside the
  // node's locks and thread setting; `step` is the step the node works on. May throw: that
  // fails the run like any node.
  std::function<void(V2VNode node, int64_t step, bool enter)> on_node;
  // The key under which a teacher branch's output reaches the join (default: its step).
  std::function<int64_t(V2VNode branch, int64_t step)> branch_key;
};

struct V2VGraphOptions {
  // Steps between the limiter and their log/checkpoint, >= 1; the source holds one more, drawn,
  // until the limiter admits it.
  std::size_t max_clips_in_flight = 2;
  int threads = 0;  // cores the nodes share; 0 = at::get_num_threads() of the caller
  V2VGraphHooks hooks;
};

// Intra-op threads of the teacher FVP and BVP passes for `threads` cores (see above).
struct TeacherThreads {
  int forward = 1, backward = 1;
  bool concurrent = false;  // the passes run at the same time
};
TeacherThreads teacher_threads(int threads, bool backward_branch);

// Trains steps.trainer().step_count() + 1 .. steps.stop_step() of a V2V run. Throws
// std::invalid_argument for another stage or bad options (before anything runs),
// std::runtime_error when the graph stops with steps left (a branch output that reached the
// join under the wrong key is never paired with another step's), else what a node threw.
void run_v2v_graph(stages::TrainingSteps& steps, const V2VGraphOptions& options = {});

}  // namespace tistsl::pipeline
