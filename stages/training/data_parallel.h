// Data-parallel training through LibTorch's c10d: one process per rank, each with its own
// trainer and its shard of the global batch (stages/training/training_data.h, BatchShard).
// Rank 0's parameters and buffers are broadcast at the start, and after every backward the
// gradients are summed over the ranks and divided by the world size, so every rank takes the
// same optimizer step.
//
// Exactness: BatchNorm3d, which IGEV trains in training mode, normalises with statistics taken
// over every rank's shard (model/sync_batch_norm.h), as over the combined batch. Each rank's
// loss is the mean over its own valid pixels (IGEV's sequence loss), and the mean of the ranks'
// gradients equals the gradient of one process training on the combined batch exactly when
// every rank's shard has the same number of valid pixels (clip terms, where every pixel is
// valid, always; labelled pairs when their validity counts agree).
//
// Backend: Gloo on cpu, NCCL on cuda when LibTorch was built with it (data_parallel_backend).
// The store is where the ranks meet: "file:PATH" (a file every rank can reach, e.g. on a shared
// disk; it must not be left over from another run) or "tcp:HOST:PORT" (rank 0 serves it).
// The c10d headers stay in the .cpp (pimpl). Not thread-safe: every rank must call the
// collectives in the same order, from one thread.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

namespace tistsl::stages {

class Trainer;
struct StepResult;

struct DataParallelOptions {
  int world_size = 1;            // processes in the group, >= 1
  int rank = 0;                  // this process, 0..world_size-1
  std::string store;             // "file:PATH" or "tcp:HOST:PORT"
  double timeout_seconds = 600;  // s: the rendezvous and each collective
};

// Where the ranks meet, parsed from "file:PATH" or "tcp:HOST:PORT".
struct StoreAddress {
  bool tcp = false;
  std::string path;  // file store
  std::string host;  // tcp store
  int port = 0;      // tcp store, 1..65535
};

// Throws std::invalid_argument("--dist-store ...") naming the accepted forms otherwise.
StoreAddress parse_store_address(const std::string& text);

// The one place that chooses the collective backend: "gloo" for cpu, "nccl" for cuda. Throws
// std::runtime_error for cuda when LibTorch was built without NCCL, and for other devices.
std::string data_parallel_backend(torch::Device device);

class DataParallel {
 public:
  // Joins the group: opens the store and meets every other rank. Throws std::invalid_argument for
  // bad options and std::runtime_error("distributed store 'STORE': ...") with one line when the
  // other ranks do not all arrive within the timeout.
  DataParallel(const DataParallelOptions& options, torch::Device device);
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }

  // Overwrites the module's parameters and buffers with rank 0's.
  void broadcast(torch::nn::Module& module);
  // Replaces each defined tensor by the mean of that tensor over the ranks, in one flattened
  // bucket per dtype; undefined tensors are skipped (every rank must pass the same shapes and
  // the same undefined ones).
  void all_reduce_mean(const std::vector<torch::Tensor>& tensors);
  // The elementwise sum of `local` over the ranks, as a new tensor (model/sync_batch_norm.h).
  torch::Tensor sum(const torch::Tensor& local);
  // The mean over the ranks of each value.
  std::vector<double> all_reduce_mean(const std::vector<double>& values);
  // Returns when every rank has called it.
  void barrier();

 private:
  struct Group;
  DataParallelOptions options_;
  std::unique_ptr<Group> group_;
};

// Makes a trainer data-parallel: broadcasts rank 0's student and teacher, synchronises the
// student's BatchNorm3d statistics over the ranks (model/sync_batch_norm.h; the teacher runs in
// eval mode), and sets the trainer's gradient_hook to all_reduce_mean of the student's gradients.
void attach_data_parallel(DataParallel& parallel, Trainer& trainer);

// A step's logged numbers as those of the global batch: the losses, EPE and confidence averaged
// over the ranks, the pairs summed.
void reduce_step_result(DataParallel& parallel, StepResult& result);

}  // namespace tistsl::stages
