// The V2V training graph with the real trainer on a tiny model (small preset, 64x96, 2 GRU
// iterations, clips of 2 frames, batch 1): concurrency, locking and pairing observed through the
// graph's hooks, and weights against the sequential loop.
#include "pipeline/v2v_training_graph.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "model/safetensors.h"
#include "stages/training/checkpoint.h"
#include "stages/training/training_log.h"
#include "tests/stages/training/training_fixtures.h"
#include "tests/synthetic_test_video.h"
#include "tests/test_paths.h"
#include "tests/weights_equal.h"

namespace tistsl::pipeline {
namespace {

using stages::testing::tiny_batch;
using stages::testing::tiny_options;
using stages::testing::tiny_student;

constexpr int64_t kSteps = 3;

struct Finished {
  int64_t step = 0;
  double loss = 0.0;
  std::string rng_state;
};

// A run over tiny random clips: batch n is tiny_batch(100 + n), its "generator state" the text
// "after draw n".
class FakeSteps final : public stages::TrainingSteps {
 public:
  explicit FakeSteps(bool no_stcfm = false,
                     stages::TrainingStage stage = stages::TrainingStage::kV2V)
      : trainer_(options(no_stcfm, stage), tiny_student(1)), stop_(kSteps) {
    config_.stage = "v2v";
  }

  const stages::TrainConfig& config() const override { return config_; }
  stages::Trainer& trainer() override { return trainer_; }
  int64_t stop_step() const override { return stop_; }

  stages::DrawnBatch draw() override {
    EXPECT_EQ(++drawing_, 1) << "draw() ran concurrently";
    const int64_t n = ++draws_;
    --drawing_;
    if (n == throw_on_draw) throw std::runtime_error("clip " + std::to_string(n) + " unreadable");
    return {tiny_batch(100 + static_cast<uint64_t>(n), 2), "after draw " + std::to_string(n)};
  }

  void finish_step(const stages::StepResult& result, double seconds,
                   const std::string& rng_state) override {
    EXPECT_GE(seconds, 0.0);
    finished.push_back({trainer_.step_count(), result.loss, rng_state});
  }

  std::vector<Finished> finished;
  int64_t throw_on_draw = 0;

 private:
  static stages::TrainerOptions options(bool no_stcfm, stages::TrainingStage stage) {
    stages::TrainerOptions o = tiny_options(stage);
    o.no_stcfm = no_stcfm;
    return o;
  }

  stages::TrainConfig config_;
  stages::Trainer trainer_;
  int64_t stop_;
  std::atomic<int> drawing_{0};
  int64_t draws_ = 0;
};

// Every hook call in order, with the teacher passes in flight and the caller's torch threads.
struct Event {
  V2VNode node;
  int64_t step;
  bool enter;
  int teachers_in_flight;
  int torch_threads;
};

class Recorder {
 public:
  V2VGraphHooks hooks() {
    V2VGraphHooks h;
    h.on_node = [this](V2VNode node, int64_t step, bool enter) {
      const bool teacher = node == V2VNode::kTeacherForward || node == V2VNode::kTeacherBackward;
      const std::lock_guard<std::mutex> lock(mutex_);
      if (teacher && enter) max_teachers = std::max(max_teachers, ++teachers_);
      events.push_back({node, step, enter, teachers_, at::get_num_threads()});
      if (teacher && !enter) --teachers_;
    };
    return h;
  }
  // Index of the first event of `node` for `step` entering or leaving; -1 when absent.
  long index(V2VNode node, int64_t step, bool enter) const {
    for (std::size_t i = 0; i < events.size(); ++i) {
      const Event& e = events[i];
      if (e.node == node && e.step == step && e.enter == enter) return static_cast<long>(i);
    }
    return -1;
  }

  std::vector<Event> events;
  int max_teachers = 0;

 private:
  std::mutex mutex_;
  int teachers_ = 0;
};

double max_model_diff(model::TisStereo& a, model::TisStereo& b) {
  double diff = 0.0;
  const auto pa = a->named_parameters();
  const auto pb = b->named_parameters();
  for (const auto& item : pa) {
    diff = std::max(diff, (item.value() - pb[item.key()]).abs().max().item<double>());
  }
  const auto ba = a->named_buffers();
  const auto bb = b->named_buffers();
  for (const auto& item : ba) {
    if (item.value().is_floating_point()) {
      diff = std::max(diff, (item.value() - bb[item.key()]).abs().max().item<double>());
    }
  }
  return diff;
}

V2VGraphOptions two_threads(V2VGraphHooks hooks = {}) {
  V2VGraphOptions options;
  options.threads = 2;
  options.hooks = std::move(hooks);
  return options;
}

TEST(V2VTrainingGraph, TeachersRunConcurrentlyEachOnHalfTheThreads) {
  FakeSteps steps;
  Recorder recorder;
  run_v2v_graph(steps, two_threads(recorder.hooks()));
  ASSERT_EQ(steps.finished.size(), static_cast<std::size_t>(kSteps));
  EXPECT_EQ(recorder.max_teachers, 2);  // FVP and BVP in flight at once
  for (const Event& e : recorder.events) {
    if (!e.enter) continue;
    if (e.node == V2VNode::kTeacherForward || e.node == V2VNode::kTeacherBackward) {
      EXPECT_EQ(e.torch_threads, 1);
    }
    if (e.node == V2VNode::kStudent || e.node == V2VNode::kEma) {
      EXPECT_EQ(e.torch_threads, 2);
    }
  }
  EXPECT_EQ(at::get_num_threads(), 2);  // the caller's count is restored
}

TEST(V2VTrainingGraph, EmaNeverOverlapsATeacherPassAndGatesTheNextStep) {
  FakeSteps steps;
  Recorder recorder;
  V2VGraphOptions options = two_threads(recorder.hooks());
  options.max_clips_in_flight = 3;  // the source may run ahead; the teachers may not
  run_v2v_graph(steps, options);
  for (const Event& e : recorder.events) {
    if (e.node == V2VNode::kEma) {
      EXPECT_EQ(e.teachers_in_flight, 0) << "EMA of step " << e.step;
    }
  }
  for (int64_t k = 2; k <= kSteps; ++k) {
    const long ema_before = recorder.index(V2VNode::kEma, k - 1, false);
    ASSERT_GE(ema_before, 0);
    EXPECT_GT(recorder.index(V2VNode::kTeacherForward, k, true), ema_before) << k;
    EXPECT_GT(recorder.index(V2VNode::kTeacherBackward, k, true), ema_before) << k;
    EXPECT_GT(recorder.index(V2VNode::kStudent, k, true),
              recorder.index(V2VNode::kFinish, k - 1, false))
        << k;
  }
}

// The sequential loop (Trainer::step split into its parts) with the graph's intra-op threads per
// pass: teachers on 1 thread each, the rest on 2. LibTorch's results depend on the thread count
// in the last bits, so this is the loop the graph must match bit for bit.
void sequential_with_graph_threads(FakeSteps& steps) {
  stages::Trainer& trainer = steps.trainer();
  while (trainer.step_count() < steps.stop_step()) {
    const stages::DrawnBatch drawn = steps.draw();
    const stages::ClipBatch& clips = drawn.batch.clips;
    at::set_num_threads(1);
    std::vector<torch::Tensor> fvp =
        trainer.teacher_predict(clips.teacher_left, clips.teacher_right, model::Mode::kForward);
    const std::vector<torch::Tensor> bvp =
        trainer.teacher_predict(clips.teacher_left, clips.teacher_right, model::Mode::kBackward);
    at::set_num_threads(2);
    const stages::TeacherTargets targets = trainer.v2v_targets(std::move(fvp), bvp);
    const stages::StepResult result = trainer.student_update(drawn.batch, targets);
    trainer.update_teacher();
    steps.finish_step(result, 0.0, drawn.rng_state);
  }
}

TEST(V2VTrainingGraph, WeightsAndCheckpointStatesEqualTheSequentialLoop) {
  FakeSteps sequential;
  sequential_with_graph_threads(sequential);
  FakeSteps graph;
  // Uneven branch times, so FVP and BVP of a step reach the join in either order.
  V2VGraphHooks hooks;
  hooks.on_node = [](V2VNode node, int64_t step, bool enter) {
    const bool slow = (node == V2VNode::kTeacherForward) == (step % 2 == 1);
    if (enter && slow) std::this_thread::sleep_for(std::chrono::milliseconds(30));
  };
  run_v2v_graph(graph, two_threads(hooks));
  ASSERT_EQ(graph.finished.size(), sequential.finished.size());
  for (std::size_t i = 0; i < graph.finished.size(); ++i) {
    EXPECT_EQ(graph.finished[i].step, static_cast<int64_t>(i) + 1);
    EXPECT_EQ(graph.finished[i].loss, sequential.finished[i].loss) << i;
    // The state after the step's own draw, although later clips were drawn ahead.
    EXPECT_EQ(graph.finished[i].rng_state, "after draw " + std::to_string(i + 1));
  }
  EXPECT_EQ(max_model_diff(graph.trainer().student(), sequential.trainer().student()), 0.0);
  EXPECT_EQ(max_model_diff(graph.trainer().teacher(), sequential.trainer().teacher()), 0.0);
}

TEST(V2VTrainingGraph, NoStcfmRunsNoBvpBranch) {
  FakeSteps sequential(true);
  stages::run_sequential_steps(sequential);
  FakeSteps graph(true);
  Recorder recorder;
  run_v2v_graph(graph, two_threads(recorder.hooks()));
  EXPECT_EQ(recorder.index(V2VNode::kTeacherBackward, 1, true), -1);
  EXPECT_GE(recorder.index(V2VNode::kTeacherForward, 1, true), 0);
  for (const Event& e : recorder.events) {
    if (e.enter && e.node == V2VNode::kTeacherForward) {
      EXPECT_EQ(e.torch_threads, 2);
    }
  }
  EXPECT_LE(max_model_diff(graph.trainer().student(), sequential.trainer().student()), 1e-6);
}

TEST(V2VTrainingGraph, AMislabelledBranchIsNeverPairedWithAnotherClip) {
  FakeSteps steps;
  Recorder recorder;
  V2VGraphOptions options = two_threads(recorder.hooks());
  options.hooks.branch_key = [](V2VNode branch, int64_t step) {
    return branch == V2VNode::kTeacherBackward && step == 2 ? 3 : step;
  };
  try {
    run_v2v_graph(steps, options);
    FAIL() << "a mislabelled BVP must stop the run";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stopped after 1 of 3 steps"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(steps.finished.size(), 1u);
  EXPECT_EQ(recorder.index(V2VNode::kTargets, 2, true), -1);  // FVP 2 waits for its own BVP
}

TEST(V2VTrainingGraph, AThrowingNodeCancelsTheRunAndItsMessageIsRethrown) {
  FakeSteps steps;
  Recorder recorder;
  V2VGraphOptions options = two_threads(recorder.hooks());
  const auto record = options.hooks.on_node;
  options.hooks.on_node = [record](V2VNode node, int64_t step, bool enter) {
    record(node, step, enter);
    if (node == V2VNode::kStudent && step == 2 && enter) {
      throw std::runtime_error("student update of step 2 failed");
    }
  };
  try {
    run_v2v_graph(steps, options);
    FAIL() << "the exception must reach the caller";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "student update of step 2 failed");
  }
  EXPECT_EQ(steps.finished.size(), 1u);
  EXPECT_EQ(recorder.index(V2VNode::kEma, 2, true), -1);
  EXPECT_EQ(recorder.index(V2VNode::kTeacherForward, 3, true), -1);

  FakeSteps source_fails;
  source_fails.throw_on_draw = 2;
  EXPECT_THROW(
      {
        try {
          run_v2v_graph(source_fails, two_threads());
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "clip 2 unreadable");
          throw;
        }
      },
      std::runtime_error);
  EXPECT_LE(source_fails.finished.size(), 1u);
}

TEST(V2VTrainingGraph, RejectsOtherStagesAndBadOptions) {
  FakeSteps i2v(false, stages::TrainingStage::kI2V);
  EXPECT_THROW(run_v2v_graph(i2v, two_threads()), std::invalid_argument);
  FakeSteps steps;
  V2VGraphOptions options;
  options.max_clips_in_flight = 0;
  EXPECT_THROW(run_v2v_graph(steps, options), std::invalid_argument);
  options.max_clips_in_flight = 1;
  options.threads = -1;
  EXPECT_THROW(run_v2v_graph(steps, options), std::invalid_argument);
  EXPECT_TRUE(steps.finished.empty());
  EXPECT_TRUE(i2v.finished.empty());
}

TEST(V2VTrainingGraph, TeacherThreadsSplitTheCoresWithoutOversubscribing) {
  const TeacherThreads two = teacher_threads(2, true);
  EXPECT_EQ(two.forward, 1);
  EXPECT_EQ(two.backward, 1);
  EXPECT_TRUE(two.concurrent);
  const TeacherThreads one = teacher_threads(1, true);
  EXPECT_EQ(one.forward + one.backward, 2);
  EXPECT_FALSE(one.concurrent);  // one core: one pass after the other
  const TeacherThreads eight = teacher_threads(8, true);
  EXPECT_EQ(eight.forward, 4);
  EXPECT_EQ(eight.backward, 3);  // one core left for the source or the log
  const TeacherThreads fvp_only = teacher_threads(8, false);
  EXPECT_EQ(fvp_only.forward, 8);
  EXPECT_FALSE(fvp_only.concurrent);
}

const std::string& video() { return tistsl::testing::synthetic_test_video("v2v_graph_video", 5); }

stages::TrainConfig run_config(const std::string& out) {
  stages::TrainConfig c;
  c.stage = "v2v";
  c.data = {video()};
  c.out = out;
  c.preset = "small";
  c.steps = kSteps;
  c.batch = 1;
  c.clip = 2;
  c.crop_height = 64;
  c.crop_width = 96;
  c.iters = 2;
  c.seed = 3;
  c.checkpoint_every = 1;
  return c;
}

using tistsl::testing::expect_same_weights;

TEST(V2VTrainingGraph, StoppedAndResumedGraphRunMatchesTheUninterruptedOne) {
  const stages::StepLoop graph = [](stages::TrainingSteps& s) { run_v2v_graph(s, two_threads()); };
  std::ostringstream progress;
  const std::string straight = tistsl::testing::scratch_dir("v2v_graph_straight") + "/run";
  stages::run_training(run_config(straight), progress, graph);
  const std::string resumed = tistsl::testing::scratch_dir("v2v_graph_resumed") + "/run";
  stages::TrainConfig first = run_config(resumed);
  first.stop_after = 1;  // the source has drawn step 2 (and maybe 3) ahead when it stops
  stages::run_training(first, progress, graph);
  EXPECT_EQ(stages::read_checkpoint(resumed + "/checkpoint.safetensors").step, 1);
  stages::TrainConfig second = run_config(resumed);
  second.resume = true;
  const stages::TrainSummary summary = stages::run_training(second, progress, graph);
  EXPECT_EQ(summary.first_step, 1);
  EXPECT_EQ(summary.last_step, kSteps);
  for (const char* file : {"weights.safetensors", "student.safetensors", "teacher.safetensors"}) {
    expect_same_weights(resumed + "/" + file, straight + "/" + file);
  }
  const auto a = stages::read_training_log(resumed + "/train_log.jsonl");
  const auto b = stages::read_training_log(straight + "/train_log.jsonl");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].step, b[i].step);
    EXPECT_EQ(a[i].loss, b[i].loss) << i;
    ASSERT_TRUE(a[i].confidence.has_value());
    EXPECT_EQ(*a[i].confidence, *b[i].confidence) << i;
  }
  EXPECT_EQ(stages::read_checkpoint(resumed + "/checkpoint.safetensors").info.rng_state,
            stages::read_checkpoint(straight + "/checkpoint.safetensors").info.rng_state);
}

}  // namespace
}  // namespace tistsl::pipeline
