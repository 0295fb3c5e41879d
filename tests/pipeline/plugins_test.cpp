// The example plugin (plugins/temporal_median/) loaded by path and used as a stage in the graph.
#include "pipeline/plugins.h"

#include <gtest/gtest.h>

#include "pipeline/inference_graph.h"
#include "tests/pipeline/graph_test_stages.h"

namespace tistsl::pipeline {
namespace {

using testing::InFlight;
using testing::RecordingSink;

// Frame i carries the disparity values[i] everywhere (a matcher that looks the value up).
class TableMatcher : public stages::MatcherStage {
 public:
  explicit TableMatcher(std::vector<float> values) : values_(std::move(values)) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kParallel; }
  cv::Mat process(const stages::StereoFrame& frame) override {
    return cv::Mat(frame.left.size(), CV_32FC1, cv::Scalar(values_.at(frame.index)));
  }

 private:
  std::vector<float> values_;
};

TEST(Plugins, TheTemporalMedianPluginRunsAsAPostProcess) {
  StageRegistry registry;
  load_plugin(registry, TISTSL_TEMPORAL_MEDIAN_PLUGIN);
  ASSERT_TRUE(registry.contains(stages::StageKind::kPostProcess, "temporal_median"));
  const StageInfo info = registry.list().front();
  EXPECT_EQ(info.origin, TISTSL_TEMPORAL_MEDIAN_PLUGIN);
  EXPECT_FALSE(info.description.empty());
  EXPECT_EQ(registry.origin(), "built-in");  // restored after the plugin registered

  InFlight flight;
  InferenceStages stages;
  stages.matcher = {"table", std::make_unique<TableMatcher>(std::vector<float>{1, 5, 2, 8, 3, 0})};
  stages.post.push_back(
      {"temporal_median",
       registry.create_post_process("temporal_median", {{"temporal_median.window", "3"}})});
  EXPECT_EQ(stages.post[0].stage->concurrency(), stages::Concurrency::kSerial);
  auto sink = std::make_unique<RecordingSink>(flight);
  RecordingSink* results = sink.get();
  stages.sinks.push_back({"recording", std::move(sink)});
  testing::TinySequence source(6);
  GraphOptions options;
  options.max_in_flight = 4;
  run_online(source, stages, options);
  // Causal medians of {1}, {1,5}, {1,5,2}, {5,2,8}, {2,8,3}, {8,3,unknown}.
  const std::vector<float> expected{1, 3, 2, 5, 3, 5.5f};
  ASSERT_EQ(results->results.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_FLOAT_EQ(results->results[i].disparity.at<float>(1, 1), expected[i]) << "frame " << i;
  }
}

TEST(Plugins, RejectsBadOptionsOfThePluginStage) {
  StageRegistry registry;
  load_plugin(registry, TISTSL_TEMPORAL_MEDIAN_PLUGIN);
  EXPECT_THROW(registry.create_post_process("temporal_median", {{"temporal_median.window", "0"}}),
               std::invalid_argument);
}

TEST(Plugins, ReportsMissingFilesLibrariesWithoutEntryPointAndDuplicates) {
  StageRegistry registry;
  try {
    load_plugin(registry, "/nonexistent/libnothing.so");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("plugin '/nonexistent/libnothing.so': cannot load", 0),
              0u)
        << e.what();
  }
  // A bare name is a file in the working directory, never a search of the library path.
  EXPECT_THROW(load_plugin(registry, "libm.so.6"), std::runtime_error);
  try {
    load_plugin(registry, TISTSL_LIBRARY_WITHOUT_ENTRY_POINT);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exports no extern \"C\" tistsl_register_stages"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(registry.list().empty());
  load_plugin(registry, TISTSL_TEMPORAL_MEDIAN_PLUGIN);
  EXPECT_THROW(load_plugin(registry, TISTSL_TEMPORAL_MEDIAN_PLUGIN), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::pipeline
