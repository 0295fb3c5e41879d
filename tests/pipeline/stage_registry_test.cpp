#include "pipeline/stage_registry.h"

#include <gtest/gtest.h>

#include "pipeline/builtin_stages.h"
#include "tests/pipeline/graph_test_stages.h"

namespace tistsl::pipeline {
namespace {

bool listed(const StageRegistry& registry, stages::StageKind kind, const std::string& name) {
  for (const StageInfo& info : registry.list()) {
    if (info.kind == kind && info.name == name) return !info.description.empty();
  }
  return false;
}

TEST(StageRegistry, HoldsTheBuiltInStagesWithDescriptions) {
  StageRegistry registry;
  register_builtin_stages(registry);
  using K = stages::StageKind;
  EXPECT_TRUE(listed(registry, K::kSource, "directory"));
  EXPECT_TRUE(listed(registry, K::kSource, "synthetic"));
  EXPECT_TRUE(listed(registry, K::kMatcher, "tis"));
  EXPECT_TRUE(listed(registry, K::kMatcher, "sgbm"));
  EXPECT_TRUE(listed(registry, K::kPostProcess, "depth"));
  EXPECT_TRUE(listed(registry, K::kPostProcess, "colour"));
  for (const char* sink : {"write_disparity", "write_depth", "write_confidence", "write_vis",
                           "write_pointcloud", "write_video"}) {
    EXPECT_TRUE(listed(registry, K::kSink, sink)) << sink;
  }
  for (const StageInfo& info : registry.list()) EXPECT_EQ(info.origin, "built-in");
}

TEST(StageRegistry, CreatesStagesByName) {
  StageRegistry registry;
  register_builtin_stages(registry);
  auto sgbm = registry.create_matcher("sgbm", {{"sgbm.num_disparities", "32"}});
  EXPECT_EQ(sgbm->concurrency(), stages::Concurrency::kParallel);
  auto source =
      registry.create_source("synthetic", "", {{"width", "64"}, {"height", "48"}, {"frames", "2"}});
  EXPECT_EQ(source->size(), 2u);
  EXPECT_EQ(source->image_size(), cv::Size(64, 48));
  EXPECT_THROW(registry.create_sink("write_disparity", {}), std::invalid_argument);  // no "out"
}

TEST(StageRegistry, NamesTheKnownStagesForAnUnknownOne) {
  StageRegistry registry;
  register_builtin_stages(registry);
  try {
    registry.create_matcher("raft", {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "unknown matcher 'raft': registered matchers are sgbm, tis (see `tistsl stages`)");
  }
  EXPECT_THROW(registry.create_post_process("blur", {}), std::invalid_argument);
}

TEST(StageRegistry, RejectsDuplicateAndEmptyNames) {
  StageRegistry registry;
  const auto factory =
      [](const stages::StageOptions&) -> std::unique_ptr<stages::PostProcessStage> {
    return std::make_unique<testing::DoublePost>();
  };
  registry.add_post_process("double", "doubles", factory);
  EXPECT_THROW(registry.add_post_process("double", "again", factory), std::invalid_argument);
  EXPECT_THROW(registry.add_post_process("", "nameless", factory), std::invalid_argument);
  EXPECT_THROW(registry.add_post_process("empty", "no factory", nullptr), std::invalid_argument);
  // Kinds have their own names.
  registry.add_sink("double", "a sink of the same name", [](const stages::StageOptions&) {
    return std::unique_ptr<stages::SinkStage>();
  });
  EXPECT_TRUE(registry.contains(stages::StageKind::kSink, "double"));
}

TEST(StageOptions, ParsesTypedValuesAndNamesBadOnes) {
  const stages::StageOptions o{{"iters", "12"}, {"eps", "2.5"}, {"flag", "yes"}, {"bad", "x1"}};
  EXPECT_EQ(o.get_int("iters", 0), 12);
  EXPECT_EQ(o.get_int("missing", 7), 7);
  EXPECT_DOUBLE_EQ(o.get_double("eps", 0), 2.5);
  EXPECT_TRUE(o.get_bool("flag", false));
  EXPECT_EQ(o.get("missing", "d"), "d");
  try {
    o.get_int("bad", 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "stage option 'bad' must be an integer, got 'x1'");
  }
  EXPECT_THROW(o.get_bool("iters", false), std::invalid_argument);
  EXPECT_THROW(o.get_double("bad", 0), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::pipeline
