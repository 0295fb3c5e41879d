// The real online and bidirectional graphs with small fake stages (graph_test_stages.h).
#include "pipeline/inference_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "stages/io/pfm.h"
#include "stages/post/writers.h"
#include "tests/pipeline/graph_test_stages.h"
#include "tests/test_paths.h"

namespace tistsl::pipeline {
namespace {

namespace fs = std::filesystem;
using testing::DoublePost;
using testing::EnterTransform;
using testing::InFlight;
using testing::RecordingMatcher;
using testing::RecordingSink;
using testing::TinySequence;

// transform -> matcher -> (post) -> [disparity and video writers] -> recording sink.
struct Fixture {
  InFlight flight;
  InferenceStages stages;
  RecordingMatcher* matcher = nullptr;
  RecordingMatcher* backward = nullptr;
  RecordingSink* sink = nullptr;

  Fixture(std::size_t throw_at = SIZE_MAX, bool bidirectional = false, const std::string& out = "",
          std::size_t post_throw_at = SIZE_MAX) {
    stages.transforms.push_back({"enter", std::make_unique<EnterTransform>(flight)});
    auto m = std::make_unique<RecordingMatcher>(bidirectional ? SIZE_MAX : throw_at);
    matcher = m.get();
    stages.matcher = {"recording", std::move(m)};
    if (bidirectional) {
      auto b = std::make_unique<RecordingMatcher>(throw_at);
      backward = b.get();
      stages.backward_matcher = {"recording", std::move(b)};
    }
    stages.post.push_back({"double", std::make_unique<DoublePost>(post_throw_at)});
    if (!out.empty()) {
      stages.sinks.push_back({"write_disparity", stages::create_disparity_writer(out)});
      stages.sinks.push_back({"write_video", stages::create_video_writer(out)});
    }
    auto s = std::make_unique<RecordingSink>(flight);
    sink = s.get();
    stages.sinks.push_back({"recording", std::move(s)});
  }
};

GraphOptions limit(std::size_t frames, std::size_t window = 4) {
  GraphOptions options;
  options.max_in_flight = frames;
  options.window = window;
  return options;
}

std::vector<std::string> names(const std::vector<stages::FrameResult>& results) {
  std::vector<std::string> out;
  for (const auto& r : results) out.push_back(r.frame.name);
  return out;
}

std::vector<std::string> expected_names(std::size_t frames) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < frames; ++i) out.push_back("img" + std::to_string(i));
  return out;
}

// Every file under `dir`; a failed run must leave only complete files named after frames < 3.
void expect_only_complete_outputs_before_frame_3(const std::string& dir) {
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "img0.pfm" || name == "img1.pfm" || name == "img2.pfm")
        << "unexpected file " << entry.path();
    EXPECT_NO_THROW(stages::read_pfm(entry.path().string())) << entry.path();
  }
}

TEST(OnlineGraph, DeliversEveryFrameInOrder) {
  Fixture f;
  TinySequence source(12);
  const RunReport report = run_online(source, f.stages, limit(3));
  EXPECT_EQ(names(f.sink->results), expected_names(12));
  std::vector<std::size_t> order(12);
  for (std::size_t i = 0; i < 12; ++i) order[i] = i;
  EXPECT_EQ(f.matcher->order, order);
  for (std::size_t i = 0; i < 12; ++i) {
    // (value + 0.5 + 100 * position in the stream) doubled by the post-process
    EXPECT_FLOAT_EQ(f.sink->results[i].disparity.at<float>(2, 3), 2.0f * (i + 0.5f + 100.0f * i));
  }
  EXPECT_TRUE(f.sink->finished);
  EXPECT_EQ(report.frames, 12u);
  ASSERT_EQ(report.stages.size(), 5u);  // source, enter, recording, double, recording sink
  for (const StageTiming& t : report.stages) EXPECT_EQ(t.seconds.size(), 12u) << t.name;
  EXPECT_GT(report.fps(), 0.0);
}

TEST(OnlineGraph, BoundsTheFramesInFlight) {
  for (const std::size_t bound : {1u, 3u}) {
    Fixture f;
    TinySequence source(16);
    const RunReport report = run_online(source, f.stages, limit(bound));
    EXPECT_LE(f.flight.max.load(), static_cast<int>(bound));
    EXPECT_LE(report.max_in_flight, bound);
    // The slow serial matcher makes frames queue up to the bound.
    if (bound > 1) {
      EXPECT_GE(f.flight.max.load(), 2);
    }
    EXPECT_EQ(f.sink->results.size(), 16u);
  }
}

TEST(OnlineGraph, AMatcherThrowingOnFrame3FailsTheRunWithItsMessage) {
  const std::string out = tistsl::testing::scratch_dir("online_failure");
  Fixture f(/*throw_at=*/3, false, out);
  TinySequence source(10);
  try {
    run_online(source, f.stages, limit(2));
    FAIL() << "the run succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "fake matcher: frame 3 is cursed");
  }
  EXPECT_LE(f.sink->results.size(), 3u);
  EXPECT_FALSE(f.sink->finished);
  EXPECT_LE(f.matcher->order.size(), 4u);  // the graph stopped feeding the matcher
  f.stages = InferenceStages{};            // as a failed command does: the stages are destroyed
  expect_only_complete_outputs_before_frame_3(out);
}

TEST(OnlineGraph, AParallelStageOrTheSourceThrowingFailsTheRun) {
  Fixture post(SIZE_MAX, false, "", /*post_throw_at=*/3);
  TinySequence source(10);
  EXPECT_THROW(
      {
        try {
          run_online(source, post.stages, limit(4));
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "double post: frame 3 overflowed");
          throw;
        }
      },
      std::runtime_error);
  Fixture reader;
  TinySequence broken(10, /*throw_at=*/3);
  try {
    run_online(broken, reader.stages, limit(4));
    FAIL() << "the run succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "tiny source: frame 3 is unreadable");
  }
  // Cancelled at once: at most the frames before 3 reached the sink, in order.
  ASSERT_LE(reader.sink->results.size(), 3u);
  for (std::size_t i = 0; i < reader.sink->results.size(); ++i) {
    EXPECT_EQ(reader.sink->results[i].frame.index, i);
  }
}

// Returns an 8-bit map: not a disparity.
class ByteMatcher : public stages::MatcherStage {
 public:
  stages::Concurrency concurrency() const override { return stages::Concurrency::kParallel; }
  cv::Mat process(const stages::StereoFrame& frame) override {
    return cv::Mat(frame.left.size(), CV_8UC1, cv::Scalar(1));
  }
};

TEST(OnlineGraph, RejectsAMatcherThatReturnsNoDisparity) {
  InferenceStages stages;
  stages.matcher = {"bytes", std::make_unique<ByteMatcher>()};
  TinySequence source(2);
  try {
    run_online(source, stages, limit(2));
    FAIL() << "the run succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("matcher 'bytes' returned a 8x6 map of type 0"),
              std::string::npos)
        << e.what();
  }
}

TEST(OnlineGraph, RejectsBadOptions) {
  Fixture f;
  TinySequence source(2);
  EXPECT_THROW(run_online(source, f.stages, limit(0)), std::invalid_argument);
  InferenceStages empty;
  EXPECT_THROW(run_online(source, empty, limit(2)), std::invalid_argument);
}

TEST(BidirectionalGraph, JoinsForwardAndBackwardWindows) {
  Fixture f(SIZE_MAX, /*bidirectional=*/true);
  TinySequence source(10);
  const RunReport report = run_bidirectional(source, f.stages, limit(8, 4));
  ASSERT_EQ(names(f.sink->results), expected_names(10));
  // Windows {0..3}, {4..7}, {8, 9}: forward in order, backward reversed, each after a reset.
  EXPECT_EQ(f.matcher->order, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(f.backward->order, (std::vector<std::size_t>{3, 2, 1, 0, 7, 6, 5, 4, 9, 8}));
  EXPECT_EQ(f.matcher->resets, 3);
  EXPECT_EQ(f.backward->resets, 3);
  for (std::size_t i = 0; i < 10; ++i) {
    const std::size_t first = i / 4 * 4, count = i < 8 ? 4 : 2;
    const float forward = i + 0.5f + 100.0f * (i - first);
    const float backward = i + 0.5f + 100.0f * (first + count - 1 - i);
    const stages::FrameResult& r = f.sink->results[i];
    EXPECT_FLOAT_EQ(r.disparity.at<float>(0, 0), 2.0f * forward) << "frame " << i;
    const double w = 1.0 / (1.0 + std::exp(10.0 * (std::abs(forward - backward) - 1.0)));
    EXPECT_NEAR(r.confidence.at<float>(0, 0), w, 1e-6) << "frame " << i;
  }
  EXPECT_EQ(report.frames, 10u);
  EXPECT_LE(report.max_in_flight, 8u);
  EXPECT_LE(f.flight.max.load(), 8);
}

TEST(BidirectionalGraph, ABackwardMatcherThrowingOnFrame3FailsTheRun) {
  const std::string out = tistsl::testing::scratch_dir("bidirectional_failure");
  Fixture f(/*throw_at=*/3, /*bidirectional=*/true, out);
  TinySequence source(12);
  try {
    run_bidirectional(source, f.stages, limit(8, 4));
    FAIL() << "the run succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "fake matcher: frame 3 is cursed");
  }
  // Frame 3 belongs to the first window: nothing of it may reach a sink.
  EXPECT_TRUE(f.sink->results.empty());
  f.stages = InferenceStages{};
  expect_only_complete_outputs_before_frame_3(out);
}

TEST(BidirectionalGraph, RejectsBadOptions) {
  TinySequence source(4);
  Fixture one_matcher;
  EXPECT_THROW(run_bidirectional(source, one_matcher.stages, limit(8, 4)), std::invalid_argument);
  Fixture f(SIZE_MAX, true);
  EXPECT_THROW(run_bidirectional(source, f.stages, limit(3, 4)), std::invalid_argument);
  EXPECT_THROW(run_bidirectional(source, f.stages, limit(4, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::pipeline
