// Data parallel in one process: two ranks as two threads meeting at a file store (Gloo over the
// machine's address or loopback), against one trainer with the combined batch.
#include "stages/training/data_parallel.h"

#include <gtest/gtest.h>

#include <exception>
#include <functional>
#include <string>
#include <thread>

#include "model/sync_batch_norm.h"
#include "stages/training/trainer.h"
#include "tests/stages/training/training_fixtures.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::max_diff;
using testing::tiny_batch;
using testing::tiny_options;
using testing::tiny_student;

// Runs body(rank, group) for ranks 0 and 1 in two threads; rethrows the first failure.
void two_ranks(const std::string& name, const std::function<void(int, DataParallel&)>& body) {
  const std::string store = "file:" + tistsl::testing::scratch_dir(name) + "/store";
  std::exception_ptr failures[2];
  std::thread ranks[2];
  for (int r = 0; r < 2; ++r) {
    ranks[r] = std::thread([&, r] {
      try {
        DataParallel group({2, r, store, 60}, torch::kCPU);
        body(r, group);
      } catch (...) {
        failures[r] = std::current_exception();
      }
    });
  }
  for (std::thread& rank : ranks) rank.join();
  for (const std::exception_ptr& failure : failures) {
    if (failure) std::rethrow_exception(failure);
  }
}

// Two samples as one batch: pairs along B of [B,...], clips along B of [T,B,...].
TrainingBatch combined(const TrainingBatch& a, const TrainingBatch& b) {
  TrainingBatch both;
  both.pairs = {torch::cat({a.pairs.left, b.pairs.left}),
                torch::cat({a.pairs.right, b.pairs.right}),
                torch::cat({a.pairs.disparity, b.pairs.disparity}),
                torch::cat({a.pairs.valid, b.pairs.valid})};
  both.clips = {torch::cat({a.clips.teacher_left, b.clips.teacher_left}, 1),
                torch::cat({a.clips.teacher_right, b.clips.teacher_right}, 1),
                torch::cat({a.clips.student_left, b.clips.student_left}, 1),
                torch::cat({a.clips.student_right, b.clips.student_right}, 1),
                {},
                {}};
  return both;
}

double max_parameter_diff(model::TisStereo& a, model::TisStereo& b) {
  const auto x = a->named_parameters();
  const auto y = b->named_parameters();
  double largest = 0.0;
  for (const auto& item : x) largest = std::max(largest, max_diff(item.value(), y[item.key()]));
  return largest;
}

// Wraps a trainer's gradient hook so that it also keeps a copy of the first step's gradients
// (after the hook: the ranks' mean in data-parallel training).
void keep_first_gradients(Trainer& trainer, std::vector<torch::Tensor>& kept) {
  auto hook = trainer.gradient_hook;
  trainer.gradient_hook = [hook, &kept](const std::vector<torch::Tensor>& parameters) {
    if (hook) hook(parameters);
    if (!kept.empty()) return;
    for (const torch::Tensor& p : parameters) {
      kept.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
    }
  };
}

// max |a - b| over the defined gradients, relative to max |b|.
double relative_gradient_diff(const std::vector<torch::Tensor>& a,
                              const std::vector<torch::Tensor>& b) {
  double diff = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(a[i].defined(), b[i].defined()) << "gradient " << i;
    if (!a[i].defined() || !b[i].defined()) continue;
    diff = std::max(diff, max_diff(a[i], b[i]));
    scale = std::max(scale, b[i].abs().max().item<double>());
  }
  EXPECT_GT(scale, 0.0);
  return diff / scale;
}

// BatchNorm3d in training mode over two ranks with half a batch each equals one BatchNorm3d over
// the whole batch: outputs, input gradients, summed affine gradients and running statistics.
TEST(DataParallel, SynchronizedBatchNorm3dEqualsTheCombinedBatch) {
  torch::manual_seed(3);
  const torch::Tensor x = torch::randn({2, 3, 2, 4, 5}) * 2 + 1;
  const torch::Tensor upstream = torch::randn({2, 3, 2, 4, 5});
  torch::nn::BatchNorm3d reference(3);
  {
    torch::NoGradGuard no_grad;
    reference->weight.uniform_(0.5, 1.5);
    reference->bias.uniform_(-1, 1);
  }
  const torch::Tensor whole = x.clone().requires_grad_(true);
  const torch::Tensor expected = reference->forward(whole);
  (expected * upstream).sum().backward();
  torch::Tensor outputs[2], input_grads[2], weight_grads[2], bias_grads[2], means[2], vars[2];
  two_ranks("data_parallel_sync_bn", [&](int rank, DataParallel& group) {
    torch::nn::BatchNorm3d bn(3);
    {
      torch::NoGradGuard no_grad;
      bn->weight.copy_(reference->weight);
      bn->bias.copy_(reference->bias);
    }
    const torch::Tensor shard = x.slice(0, rank, rank + 1).clone().requires_grad_(true);
    const model::CrossRankSum sum = [&group](const torch::Tensor& t) { return group.sum(t); };
    outputs[rank] = model::synchronized_batch_norm3d(shard, *bn, sum);
    (outputs[rank] * upstream.slice(0, rank, rank + 1)).sum().backward();
    input_grads[rank] = shard.grad();
    weight_grads[rank] = bn->weight.grad();
    bias_grads[rank] = bn->bias.grad();
    means[rank] = bn->running_mean.clone();
    vars[rank] = bn->running_var.clone();
  });
  EXPECT_LT(max_diff(torch::cat({outputs[0], outputs[1]}), expected), 1e-5);
  EXPECT_LT(max_diff(torch::cat({input_grads[0], input_grads[1]}), whole.grad()), 1e-5);
  EXPECT_LT(max_diff(weight_grads[0] + weight_grads[1], reference->weight.grad()), 1e-4);
  EXPECT_LT(max_diff(bias_grads[0] + bias_grads[1], reference->bias.grad()), 1e-4);
  for (int rank = 0; rank < 2; ++rank) {
    EXPECT_LT(max_diff(means[rank], reference->running_mean), 1e-6);
    EXPECT_LT(max_diff(vars[rank], reference->running_var), 1e-6);
  }
  // Without synchronisation a shard's own statistics give other outputs: the test can fail.
  torch::nn::BatchNorm3d alone(3);
  EXPECT_GT(max_diff(alone->forward(x.slice(0, 0, 1)), expected.slice(0, 0, 1)), 1e-2);
}

// The model and batch in float64. The step's gradient is chaotic in the rounding of its inputs
// (measured on the tiny model in float32: a 1e-6 relative change of one image moves the first
// gradients by 1.5e-4 relative, single parameters by up to 1%, through the floor of the sampling
// positions and the ReLU thresholds), so the last-bit differences between batch-1 and batch-2
// kernels hide what the test is about. In float64 they are ~1e-16, and what remains is the
// data-parallel arithmetic.
model::TisStereo in_double(model::TisStereo model) {
  model->to(torch::kDouble);
  return model;
}

TrainingBatch in_double(const TrainingBatch& batch) {
  TrainingBatch out = batch;
  for (torch::Tensor* t : {&out.pairs.left, &out.pairs.right, &out.pairs.disparity,
                           &out.pairs.valid, &out.clips.teacher_left, &out.clips.teacher_right,
                           &out.clips.student_left, &out.clips.student_right}) {
    if (t->defined()) *t = t->to(torch::kDouble);
  }
  return out;
}

// Two ranks with one sample each take the step of one trainer with both samples: the
// all-reduced gradient equals the combined batch's (BatchNorm3d synchronised), the ranks stay
// bit-identical, and after two steps their weights equal the combined batch's. Without the
// synchronised BatchNorm3d the same comparison fails (checked: the last case).
TEST(DataParallel, TwoRanksTrainAsTheCombinedBatch) {
  constexpr int kSteps = 2;
  TrainerOptions options = tiny_options(TrainingStage::kPretrain);
  options.iters = 1;
  std::vector<TrainingBatch> samples;  // step s: samples 2s (rank 0) and 2s + 1 (rank 1)
  for (int i = 0; i < 2 * kSteps; ++i) samples.push_back(in_double(tiny_batch(20 + i)));
  std::vector<torch::Tensor> combined_gradients;
  Trainer reference(options, in_double(tiny_student(0)));
  keep_first_gradients(reference, combined_gradients);
  for (int s = 0; s < kSteps; ++s) reference.step(combined(samples[2 * s], samples[2 * s + 1]));
  // Two ranks; with `synchronized` false, BatchNorm3d normalises each rank's shard alone.
  const auto train_two_ranks = [&](bool synchronized, std::vector<torch::Tensor> gradients[2]) {
    // Rank 1 starts from other weights: the broadcast must replace them by rank 0's.
    model::TisStereo students[2] = {in_double(tiny_student(0)), in_double(tiny_student(9))};
    std::unique_ptr<Trainer> trainers[2];
    two_ranks(synchronized ? "data_parallel_trainers" : "data_parallel_unsynchronized",
              [&](int rank, DataParallel& group) {
                trainers[rank] = std::make_unique<Trainer>(options, students[rank]);
                attach_data_parallel(group, *trainers[rank]);
                if (!synchronized) model::synchronize_batch_norm3d(*students[rank], {});
                keep_first_gradients(*trainers[rank], gradients[rank]);
                for (int s = 0; s < kSteps; ++s) {
                  StepResult result = trainers[rank]->step(samples[2 * s + rank]);
                  reduce_step_result(group, result);
                  EXPECT_EQ(result.pairs, 2);  // one pair on each of two ranks
                }
              });
    EXPECT_EQ(max_parameter_diff(trainers[0]->student(), trainers[1]->student()), 0.0);
    return max_parameter_diff(trainers[0]->student(), reference.student());
  };
  std::vector<torch::Tensor> gradients[2];
  const double weights = train_two_ranks(true, gradients);
  for (int rank = 0; rank < 2; ++rank) {
    const double to_combined = relative_gradient_diff(gradients[rank], combined_gradients);
    std::cout << "rank " << rank << ": max |g - g_combined| / max |g_combined| " << to_combined
              << "\n";
    EXPECT_LT(to_combined, 1e-9) << "rank " << rank;
  }
  std::cout << kSteps << " steps: max |w_rank - w_combined| " << weights << "\n";
  EXPECT_LT(weights, 1e-9);
  Trainer untrained(options, in_double(tiny_student(0)));
  EXPECT_GT(max_parameter_diff(untrained.student(), reference.student()), 1e-4);
  std::vector<torch::Tensor> unsynchronized[2];
  const double apart = train_two_ranks(false, unsynchronized);
  const double gradient_apart = relative_gradient_diff(unsynchronized[0], combined_gradients);
  std::cout << "unsynchronized BatchNorm3d: gradients " << gradient_apart << ", weights " << apart
            << "\n";
  EXPECT_GT(gradient_apart, 1e-4);
}

TEST(DataParallel, AveragesValuesAndTensorsAndBroadcastsModules) {
  two_ranks("data_parallel_collectives", [](int rank, DataParallel& group) {
    EXPECT_EQ(group.rank(), rank);
    EXPECT_EQ(group.world_size(), 2);
    EXPECT_EQ(group.all_reduce_mean(std::vector<double>{1.0 + rank, -2.0 * rank}),
              (std::vector<double>{1.5, -1.0}));
    torch::Tensor values = torch::full({3, 2}, static_cast<float>(rank));
    group.all_reduce_mean({values, torch::Tensor()});  // undefined tensors are skipped
    EXPECT_TRUE(torch::allclose(values, torch::full({3, 2}, 0.5f)));
    torch::nn::BatchNorm1d module(4);
    {
      torch::NoGradGuard no_grad;
      module->weight.fill_(static_cast<float>(rank + 3));
      module->running_mean.fill_(static_cast<float>(rank + 5));
    }
    group.broadcast(*module);
    EXPECT_TRUE(torch::equal(module->weight, torch::full({4}, 3.0f)));
    EXPECT_TRUE(torch::equal(module->running_mean, torch::full({4}, 5.0f)));
    group.barrier();
  });
}

TEST(DataParallel, RejectsBadSettingsWithTheRule) {
  EXPECT_THROW(parse_store_address("nfs:/x"), std::invalid_argument);
  EXPECT_THROW(parse_store_address("tcp:host:70000"), std::invalid_argument);
  EXPECT_THROW(parse_store_address("file:"), std::invalid_argument);
  const StoreAddress tcp = parse_store_address("tcp:10.0.0.2:29500");
  EXPECT_TRUE(tcp.tcp);
  EXPECT_EQ(tcp.host, "10.0.0.2");
  EXPECT_EQ(tcp.port, 29500);
  EXPECT_EQ(parse_store_address("file:/tmp/s").path, "/tmp/s");
  EXPECT_EQ(data_parallel_backend(torch::kCPU), "gloo");
  try {
    data_parallel_backend(torch::Device(torch::kCUDA, 0));
    FAIL() << "cuda without NCCL was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("needs NCCL"), std::string::npos) << error.what();
  }
  EXPECT_THROW(DataParallel({2, 2, "file:/tmp/x", 1}, torch::kCPU), std::invalid_argument);
  EXPECT_THROW(DataParallel({2, 0, "file:/tmp/x", 0}, torch::kCPU), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
