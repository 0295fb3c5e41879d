// `tistsl stages`: every registered stage with its kind and a one-line description.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

TEST(StagesCommand, ListsEveryBuiltInStageWithADescription) {
  const CommandResult run = run_tistsl("stages", /*merge_stderr=*/false);
  ASSERT_EQ(run.status, 0) << run.output;
  for (const char* stage : {"directory", "synthetic", "tis", "sgbm", "depth", "colour",
                            "write_disparity", "write_video", "write_confidence"}) {
    EXPECT_NE(run.output.find(std::string(" ") + stage + " "), std::string::npos) << stage;
  }
  std::istringstream lines(run.output);
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    ++count;
    std::istringstream fields(line);
    std::string kind, name, first_word;
    fields >> kind >> name >> first_word;
    EXPECT_FALSE(first_word.empty()) << "no description: " << line;
    EXPECT_TRUE(kind == "source" || kind == "transform" || kind == "matcher" ||
                kind == "post-process" || kind == "sink")
        << line;
  }
  EXPECT_GE(count, 13);
}

TEST(StagesCommand, ListsPluginStagesWithTheirLibrary) {
  const CommandResult run =
      run_tistsl(std::string("stages --plugin ") + TISTSL_TEMPORAL_MEDIAN_PLUGIN, false);
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("temporal_median"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(std::string("[plugin ") + TISTSL_TEMPORAL_MEDIAN_PLUGIN + "]"),
            std::string::npos);
  const CommandResult bad = run_tistsl("stages --plugin /nonexistent/lib.so");
  EXPECT_NE(bad.status, 0);
  EXPECT_EQ(bad.output.rfind("error: plugin '/nonexistent/lib.so': cannot load", 0), 0u)
      << bad.output;
}

}  // namespace
}  // namespace tistsl::tools
