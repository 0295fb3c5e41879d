// Data-parallel `tistsl train`: two local ranks (--nproc 2, Gloo over loopback) with --batch 1
// each against one process with --batch 2, on a synthetic video whose ground truth is valid at
// every pixel, so that every sample has the same number of valid pixels and the mean of the
// ranks' gradients is exactly the combined batch's gradient (stages/training/data_parallel.h).
// Small preset, 64x96 crops, 1 iteration, one thread per process.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>
#include <set>
#include <string>

#include "model/safetensors.h"
#include "stages/io/pfm.h"
#include "stages/training/training_log.h"
#include "tests/synthetic_test_video.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"
#include "tools/cli/train_launcher.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

// A 128x96 synthetic video of 4 frames whose disparity is made valid everywhere (the pixels
// whose match leaves the image get 1 px), written once per test binary.
const std::string& full_valid_video() {
  static const std::string dir = [] {
    const std::string path = tistsl::testing::synthetic_test_video("train_distributed_video", 4);
    for (const auto& entry : fs::directory_iterator(path + "/disparity")) {
      cv::Mat disparity = stages::read_pfm(entry.path().string());
      disparity.setTo(1.0f, disparity <= 0.0f);
      stages::write_pfm(entry.path().string(), disparity);
    }
    return path;
  }();
  return dir;
}

std::string train_args(const std::string& stage, const std::string& out, int batch) {
  return "train --stage " + stage + " --data " + full_valid_video() + " --out " + out +
         " --preset small --batch " + std::to_string(batch) +
         " --clip 2 --crop 64x96 --iters 1 --threads 1 --seed 5";
}

std::string float64_args(const std::string& stage, const std::string& out, int batch) {
  return train_args(stage, out, batch) + " --float64";
}

// The largest |a - b| over every tensor of two weight files with the same keys and shapes.
double max_difference(const std::string& a, const std::string& b) {
  const model::SafetensorsFile x = model::read_safetensors(a);
  const model::SafetensorsFile y = model::read_safetensors(b);
  EXPECT_EQ(x.tensors.size(), y.tensors.size());
  double largest = 0.0;
  for (const auto& [key, tensor] : x.tensors) {
    if (!y.tensors.count(key) || y.tensors.at(key).sizes() != tensor.sizes()) {
      ADD_FAILURE() << key << " is missing or misshapen in " << b;
      return 1e30;
    }
    const torch::Tensor diff = (tensor.to(torch::kDouble) - y.tensors.at(key).to(torch::kDouble));
    largest = std::max(largest, diff.abs().max().item<double>());
  }
  return largest;
}

std::set<std::string> files_in(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename());
  return names;
}

// Runs `args` once as one process with --batch 2 and once as --nproc 2 with --batch 1 each, in
// float64: in float32 the last-bit differences between batch-1 and batch-2 kernels are amplified
// by the network's discontinuities (sampling positions, ReLU thresholds) to ~1e-4 relative in the
// gradients, and AdamW turns those into weight differences of up to ~lr per step (measured here:
// 6.5e-4 after 3 pretraining steps), which says nothing about the data-parallel arithmetic.
// Returns the two run directories.
std::pair<std::string, std::string> one_and_two_ranks(const std::string& stage,
                                                      const std::string& extra) {
  const std::string root = tistsl::testing::scratch_dir("train_distributed_" + stage);
  const std::string one = root + "/one", two = root + "/two";
  const CommandResult single = run_tistsl(float64_args(stage, one, 2) + extra);
  EXPECT_EQ(single.status, 0) << single.output;
  const CommandResult ranks = run_tistsl(float64_args(stage, two, 1) + extra + " --nproc 2");
  EXPECT_EQ(ranks.status, 0) << ranks.output;
  EXPECT_NE(ranks.output.find("trained with 2 data-parallel processes"), std::string::npos)
      << ranks.output;
  return {one, two};
}

TEST(TrainDistributed, TwoRanksMatchOneProcessWithTheCombinedBatch) {
  const auto [one, two] = one_and_two_ranks("pretrain", " --steps 3");
  const double pretrain =
      max_difference(one + "/weights.safetensors", two + "/weights.safetensors");
  std::cout << "pretrain, 3 steps: max |w1 - w2| = " << pretrain << "\n";
  EXPECT_LT(pretrain, 1e-5);
  // Rank 0 alone writes, and the launcher removes the store.
  EXPECT_EQ(files_in(two), files_in(one));
  const auto log_one = stages::read_training_log(one + "/train_log.jsonl");
  const auto log_two = stages::read_training_log(two + "/train_log.jsonl");
  ASSERT_EQ(log_two.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {  // the logged loss is that of the global batch
    EXPECT_NEAR(log_one[i].loss, log_two[i].loss, 1e-5 * log_one[i].loss) << "step " << i + 1;
  }
  // A teacher stage from the pretrained weights: student and EMA teacher broadcast from rank 0.
  const auto [i2v_one, i2v_two] =
      one_and_two_ranks("i2v", " --steps 2 --momentum 0.5 --init " + one + "/weights.safetensors");
  const double student =
      max_difference(i2v_one + "/student.safetensors", i2v_two + "/student.safetensors");
  const double teacher =
      max_difference(i2v_one + "/teacher.safetensors", i2v_two + "/teacher.safetensors");
  std::cout << "i2v, 2 steps: max |w1 - w2| student " << student << ", teacher " << teacher << "\n";
  EXPECT_LT(student, 1e-5);
  EXPECT_LT(teacher, 1e-5);
  EXPECT_GT(max_difference(one + "/weights.safetensors", i2v_two + "/student.safetensors"), 1e-4)
      << "the i2v steps changed nothing";
}

TEST(TrainDistributed, ResumesWithTheSameWorldSizeOnly) {
  const std::string root = tistsl::testing::scratch_dir("train_distributed_resume");
  const std::string args = train_args("pretrain", root + "/run", 1) + " --steps 2 --nproc 2";
  CommandResult run = run_tistsl(args + " --stop-after 1");
  ASSERT_EQ(run.status, 0) << run.output;
  run = run_tistsl(train_args("pretrain", root + "/run", 1) + " --steps 2 --resume");
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("was written by 2 data-parallel process(es), this run has "
                            "--world-size 1"),
            std::string::npos)
      << run.output;
  run = run_tistsl(args + " --resume");
  ASSERT_EQ(run.status, 0) << run.output;
  const CommandResult straight =
      run_tistsl(train_args("pretrain", root + "/straight", 1) + " --steps 2 --nproc 2");
  ASSERT_EQ(straight.status, 0) << straight.output;
  EXPECT_EQ(
      max_difference(root + "/run/weights.safetensors", root + "/straight/weights.safetensors"),
      0.0);
}

// A TCP port that nothing listens on (bound once by the kernel's choice, then closed).
int unused_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  socklen_t length = sizeof(address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

std::size_t line_count(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST(TrainDistributed, RankThatCannotReachTheStoreTimesOutWithOneLine) {
  const std::string root = tistsl::testing::scratch_dir("train_distributed_timeout");
  const std::string tcp = "tcp:127.0.0.1:" + std::to_string(unused_port());
  for (const std::string& store : {tcp, "file:" + root + "/store"}) {
    const auto start = std::chrono::steady_clock::now();
    const CommandResult run = run_tistsl(train_args("pretrain", root + "/run", 1) +
                                         " --steps 1 --world-size 2 --rank 1 --dist-timeout 1 " +
                                         "--dist-store " + store);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_NE(run.status, 0);
    EXPECT_EQ(run.output.rfind("error: distributed store '" + store + "': rank 1 of 2 did not " +
                                   "meet the other ranks within 1 s",
                               0),
              0u)
        << run.output;
    EXPECT_EQ(line_count(run.output), 1u) << run.output;
    EXPECT_LT(seconds, 15.0);
  }
  EXPECT_FALSE(fs::exists(root + "/run/train.json"));  // a rank other than 0 writes nothing
}

TEST(TrainDistributed, NprocStopsTheOtherRanksWhenOneFails) {
  // Ranks of a shell script: rank 1 fails at once, rank 0 would sleep for a minute. The
  // launcher appends "--world-size 2 --rank R --dist-store file:X": $0..$5 of the script.
  const std::string script =
      "if [ \"$3\" = 1 ]; then echo 'error: rank one broke' >&2; exit 3; "
      "fi; sleep 60";
  const std::string store = tistsl::testing::scratch_dir("train_distributed_launcher") + "/store";
  const auto start = std::chrono::steady_clock::now();
  try {
    run_local_ranks({"/bin/sh", "-c", script}, 2, store);
    FAIL() << "a failing rank went unreported";
  } catch (const std::runtime_error& error) {
    EXPECT_STREQ(error.what(),
                 "--nproc 2: rank 1 failed (exit status 3): rank one broke; the other ranks were "
                 "stopped");
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
  EXPECT_EQ(without_nproc({"tistsl", "train", "--nproc", "2", "--batch", "1", "--nproc=3"}),
            (std::vector<std::string>{"tistsl", "train", "--batch", "1"}));
  // Through the binary: both ranks fail on the data; one line names the rank and the reason.
  const CommandResult run = run_tistsl("train --stage pretrain --data " + store +
                                       "-missing --out " + store + "-run --nproc 2");
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("error: --nproc 2: rank "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("training data '" + store + "-missing'"), std::string::npos)
      << run.output;
  EXPECT_EQ(line_count(run.output), 1u) << run.output;
}

}  // namespace
}  // namespace tistsl::tools
