// `tistsl train` end to end: the real binary on a tiny synthetic video, small preset, 64x96
// crops and 2 iterations, so each run takes about a second.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "model/safetensors.h"
#include "stages/training/checkpoint.h"
#include "stages/training/training_log.h"
#include "tests/synthetic_test_video.h"
#include "tests/test_paths.h"
#include "tests/weights_equal.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

constexpr int kSteps = 4;

const std::string& video() {
  return tistsl::testing::synthetic_test_video("train_command_video", 5);
}

// One thread, so that tests running side by side do not slow each other down; a resumed run must
// use the same thread count as the run it continues to be bit-identical.
std::string train_args(const std::string& stage, const std::string& out,
                       const std::string& batch = "1", const std::string& crop = "64x96") {
  return "train --stage " + stage + " --data " + video() + " --out " + out +
         " --preset small --batch " + batch + " --clip 2 --crop " + crop +
         " --iters 2 --threads 1 --seed 3";
}

// The pretraining run of kSteps steps that the resume tests must reproduce.
const std::string& uninterrupted_run() {
  static const std::string out = [] {
    const std::string dir = tistsl::testing::program_scratch_dir("train_command_straight") + "/run";
    const CommandResult run =
        run_tistsl(train_args("pretrain", dir) + " --steps " + std::to_string(kSteps));
    EXPECT_EQ(run.status, 0) << run.output;
    return dir;
  }();
  return out;
}

using tistsl::testing::expect_same_weights;

std::size_t line_count(const std::string& path) {
  std::ifstream in(path);
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) lines += line.empty() ? 0 : 1;
  return lines;
}

TEST(TrainCommand, WritesWeightsLogAndPlotThatPredictUses) {
  const std::string out = uninterrupted_run();
  for (const char* file : {"weights.safetensors", "student.safetensors", "checkpoint.safetensors",
                           "train_log.jsonl", "train_curves.png", "train.json"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(out) / file)) << file;
  }
  EXPECT_FALSE(fs::exists(fs::path(out) / "teacher.safetensors"));  // pretraining has none
  const auto records = stages::read_training_log(out + "/train_log.jsonl");
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kSteps));
  EXPECT_EQ(records.back().step, kSteps);
  EXPECT_GT(records.front().loss, 0.0);
  EXPECT_GT(records.front().pairs_per_second, 0.0);
  EXPECT_GT(records[1].lr, records.front().lr);  // one-cycle warm-up
  EXPECT_TRUE(records.front().epe.has_value());
  const std::string frame = fs::directory_iterator(video() + "/left")->path().string();
  const CommandResult predict =
      run_tistsl("predict --weights " + out + "/weights.safetensors --left " + frame + " --right " +
                 frame + " --iters 2 --out " + out + "/predicted.pfm");
  EXPECT_EQ(predict.status, 0) << predict.output;
  EXPECT_TRUE(fs::is_regular_file(out + "/predicted.pfm"));
}

TEST(TrainCommand, StopAndResumeMatchesTheUninterruptedRun) {
  const std::string out = tistsl::testing::scratch_dir("train_command_resume") + "/run";
  const std::string args = train_args("pretrain", out) + " --steps " + std::to_string(kSteps);
  const CommandResult first = run_tistsl(args + " --stop-after " + std::to_string(kSteps / 2));
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_FALSE(fs::exists(out + "/weights.safetensors"));
  EXPECT_NE(first.output.find("continue with --resume"), std::string::npos) << first.output;
  const CommandResult second = run_tistsl(args + " --resume");
  ASSERT_EQ(second.status, 0) << second.output;
  EXPECT_EQ(stages::read_training_log(out + "/train_log.jsonl").size(),
            static_cast<std::size_t>(kSteps));
  expect_same_weights(out + "/weights.safetensors", uninterrupted_run() + "/weights.safetensors");
}

TEST(TrainCommand, ResumeAfterSigkillMatchesTheUninterruptedRun) {
  const std::string out = tistsl::testing::scratch_dir("train_command_kill") + "/run";
  const std::string args = train_args("pretrain", out) + " --steps " + std::to_string(kSteps);
  const std::string command = "exec " + std::string(TISTSL_EXECUTABLE) + " " + args +
                              " --checkpoint-every 1 > " + out + ".out 2>&1";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it right after step 2 is logged: its checkpoint is then being written.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (line_count(out + "/train_log.jsonl") < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  const stages::LoadedCheckpoint checkpoint =
      stages::read_checkpoint(out + "/checkpoint.safetensors");
  EXPECT_GE(checkpoint.step, 1);  // whole under its final name: step 1, or 2 when renamed in time
  EXPECT_LE(checkpoint.step, 2);
  const CommandResult resumed = run_tistsl(args + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  expect_same_weights(out + "/weights.safetensors", uninterrupted_run() + "/weights.safetensors");
  EXPECT_EQ(stages::read_training_log(out + "/train_log.jsonl").size(),
            static_cast<std::size_t>(kSteps));
}

TEST(TrainCommand, RefusesInconsistentRuns) {
  const std::string out = uninterrupted_run();
  CommandResult run = run_tistsl(train_args("pretrain", out) + " --steps 4");
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("already holds a checkpoint; pass --resume"), std::string::npos)
      << run.output;
  run = run_tistsl(train_args("pretrain", out, "2") + " --steps 4 --resume");
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("was written with batch = 1"), std::string::npos) << run.output;
  run = run_tistsl(train_args("i2v", out + "-x") + " --no-stcfm");
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("error: --no-stcfm applies to --stage v2v"), std::string::npos)
      << run.output;
  run = run_tistsl(train_args("pretrain", out + "-y", "1", "64x90"));
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("--crop must be HxW with positive multiples of 32"), std::string::npos)
      << run.output;
}

TEST(TrainCommand, V2VRunExportsStudentAndTeacher) {
  const std::string out = tistsl::testing::scratch_dir("train_command_v2v") + "/run";
  const CommandResult run = run_tistsl(train_args("v2v", out) + " --steps 1 --eps 5 --tau 3");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_TRUE(fs::is_regular_file(out + "/teacher.safetensors"));
  const auto records = stages::read_training_log(out + "/train_log.jsonl");
  ASSERT_EQ(records.size(), 1u);
  ASSERT_TRUE(records[0].confidence.has_value());
  EXPECT_GT(*records[0].confidence, 0.0);
  EXPECT_LE(*records[0].confidence, 1.0);
  EXPECT_EQ(records[0].image_loss, 0.0);
}

}  // namespace
}  // namespace tistsl::tools
