// `tistsl bench [pipeline]`: matcher-only and whole-pipeline throughput on the same frames.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

const std::string kSmallSynthetic =
    " synthetic --source synthetic --set width=96 --set height=64 --set frames=3 --matcher sgbm "
    "--set sgbm.num_disparities=16 --frames 3 --threads 2";

TEST(BenchCommand, ReportsPerStageLatencyFpsAndPeakMemoryAsJson) {
  const CommandResult run = run_tistsl("bench" + kSmallSynthetic + " --json", false);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.output);
  EXPECT_EQ(j.at("width"), 96);
  EXPECT_EQ(j.at("height"), 64);
  EXPECT_EQ(j.at("threads"), 2);
  EXPECT_EQ(j.at("frames"), 3);
  // --precision auto, as in infer: resolved to fp32 or bf16, and the reason given.
  EXPECT_TRUE(j.at("precision") == "fp32" || j.at("precision") == "bf16") << j.at("precision");
  EXPECT_EQ(j.at("precision_reason").get<std::string>().rfind("auto: ", 0), 0u);
  EXPECT_GT(j.at("matcher_only").at("fps").get<double>(), 0.0);
  EXPECT_GE(j.at("matcher_only").at("p90_s").get<double>(),
            j.at("matcher_only").at("median_s").get<double>());
  EXPECT_GT(j.at("pipeline").at("fps").get<double>(), 0.0);
  EXPECT_GT(j.at("peak_rss_mb").get<double>(), 10.0);
  const double busy = j.at("matcher_busy_in_pipeline").get<double>();
  EXPECT_GT(busy, 0.0);
  bool matcher_timed = false;
  for (const auto& stage : j.at("pipeline").at("stages")) {
    EXPECT_EQ(stage.at("calls"), 3) << stage;
    EXPECT_GE(stage.at("p90_s").get<double>(), stage.at("median_s").get<double>()) << stage;
    matcher_timed |= stage.at("name") == "sgbm";
  }
  EXPECT_TRUE(matcher_timed);
}

TEST(BenchCommand, PipelineSubcommandPrintsATable) {
  const CommandResult table = run_tistsl("bench pipeline" + kSmallSynthetic, false);
  ASSERT_EQ(table.status, 0) << table.output;
  EXPECT_NE(table.output.find("matcher-only fps"), std::string::npos) << table.output;
  EXPECT_NE(table.output.find("pipeline fps"), std::string::npos);
  EXPECT_NE(table.output.find("p90_s"), std::string::npos);
}

TEST(BenchCommand, RejectsTheOfflineMode) {
  const CommandResult bad = run_tistsl("bench" + kSmallSynthetic + " --mode bidirectional");
  EXPECT_NE(bad.status, 0);
  EXPECT_EQ(bad.output.rfind("error: --mode must be ip or fvp (bench runs the online graph), got "
                             "'bidirectional'",
                             0),
            0u)
      << bad.output;
}

// --device is read once, as the flag is parsed, by the same rule in every command that has it.
TEST(BenchCommand, BadDeviceIsOneErrorLineInEveryCommand) {
  for (const std::string command : {"bench" + kSmallSynthetic, std::string("bench model"),
                                    std::string("infer --out /nonexistent/never")}) {
    const CommandResult bad = run_tistsl(command + " --device tpu");
    EXPECT_NE(bad.status, 0) << command;
    EXPECT_EQ(bad.output, "error: --device must be cpu, cuda or cuda:N, got 'tpu'\n") << command;
  }
}

}  // namespace
}  // namespace tistsl::tools
