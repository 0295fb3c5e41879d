// `tistsl bench model` end to end on the small preset.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

TEST(BenchModel, ReportsTimingsMemoryAndArithmeticAsJson) {
  for (const std::string mode : {"ip", "fvp"}) {
    const CommandResult run = run_tistsl(
        "bench model --preset small --height 64 --width 96 --iters 2 --reps 2 --threads 2 --json "
        "--mode " +
            mode,
        /*merge_stderr=*/false);
    ASSERT_EQ(run.status, 0) << run.output;
    const nlohmann::json report = nlohmann::json::parse(run.output);
    EXPECT_EQ(report.at("mode"), mode);
    EXPECT_EQ(report.at("times_s").size(), 2u);
    EXPECT_GT(report.at("median_s").get<double>(), 0.0);
    EXPECT_GT(report.at("peak_rss_mb").get<double>(), 10.0);
    EXPECT_GT(report.at("gflop").get<double>(), 0.1);
    EXPECT_GT(report.at("reference_conv_gflops").get<double>(), 0.0);
    EXPECT_EQ(report.at("threads"), 2);
  }
}

TEST(BenchModel, CountsTheOfficialArithmetic) {
  // 256x320, 12 iterations: 178.6 GMAC by the blueprint's per-layer count (357 GFLOP).
  const CommandResult run = run_tistsl(
      "bench model --height 256 --width 320 --iters 1 --reps 1 --threads 2 --json", false);
  ASSERT_EQ(run.status, 0) << run.output;
  const double gflop = nlohmann::json::parse(run.output).at("gflop").get<double>();
  EXPECT_NEAR(gflop, 100.26, 0.5);
}

TEST(BenchModel, RejectsBadSizesAndModes) {
  const CommandResult odd = run_tistsl("bench model --height 100");
  EXPECT_NE(odd.status, 0);
  EXPECT_NE(odd.output.find("error: --height and --width must be positive multiples of 32"),
            std::string::npos)
      << odd.output;
  const CommandResult mode = run_tistsl("bench model --mode bvp");
  EXPECT_NE(mode.status, 0);
  EXPECT_NE(mode.output.find("--mode must be ip or fvp"), std::string::npos) << mode.output;
  const CommandResult precision = run_tistsl("bench model --precision fp16");
  EXPECT_NE(precision.status, 0);
  EXPECT_NE(precision.output.find("--precision must be fp32, bf16 or auto"), std::string::npos);
}

}  // namespace
}  // namespace tistsl::tools
