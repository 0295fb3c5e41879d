#include "stages/training/training_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

StepRecord record(int64_t step, bool video) {
  StepRecord r;
  r.step = step;
  r.loss = 10.0 / static_cast<double>(step);
  r.image_loss = r.loss * 0.75;
  r.video_loss = r.loss * 0.25;
  r.lr = 1e-4 * static_cast<double>(step);
  if (video) r.confidence = 0.5 + 0.01 * static_cast<double>(step);
  if (!video) r.epe = 3.0 / static_cast<double>(step);
  r.grad_norm = 2.0;
  r.pairs_per_second = 4.5;
  r.seconds = 0.25;
  return r;
}

TEST(TrainingLog, JsonLineRoundTrip) {
  const StepRecord a = record(3, true);
  const StepRecord b = parse_json_line(to_json_line(a), "test");
  EXPECT_EQ(b.step, 3);
  EXPECT_DOUBLE_EQ(b.loss, a.loss);
  EXPECT_DOUBLE_EQ(b.lr, a.lr);
  ASSERT_TRUE(b.confidence.has_value());
  EXPECT_DOUBLE_EQ(*b.confidence, *a.confidence);
  EXPECT_FALSE(b.epe.has_value());
  EXPECT_NE(to_json_line(a).find("\"epe\":null"), std::string::npos);
  EXPECT_THROW(parse_json_line("{\"step\": 1}", "test"), std::runtime_error);
}

TEST(TrainingLog, GradientNormsPerModuleRoundTripAndOldLogsStillRead) {
  StepRecord a = record(4, false);
  a.grad_norms = {{"fusion", 0.5}, {"gru", 12.0}};
  const StepRecord b = parse_json_line(to_json_line(a), "test");
  EXPECT_EQ(b.grad_norms, a.grad_norms);
  // A line of an earlier build has no "grad_norms".
  const StepRecord old = parse_json_line(
      R"({"step": 1, "loss": 2, "image_loss": 2, "video_loss": 0, "lr": 1e-4, "confidence": null,)"
      R"( "epe": null, "grad_norm": 3, "pairs_per_s": 1, "seconds": 1})",
      "test");
  EXPECT_TRUE(old.grad_norms.empty());
  EXPECT_DOUBLE_EQ(old.grad_norm, 3.0);
  EXPECT_FALSE(old.keyframe_loss.has_value());
}

TEST(TrainingLog, KeyframeLossIsWrittenOnlyWhenTheStepHadOne) {
  StepRecord a = record(5, false);
  EXPECT_EQ(to_json_line(a).find("keyframe_loss"), std::string::npos);
  a.keyframe_loss = 1.25;
  const StepRecord b = parse_json_line(to_json_line(a), "test");
  ASSERT_TRUE(b.keyframe_loss.has_value());
  EXPECT_DOUBLE_EQ(*b.keyframe_loss, 1.25);
}

TEST(TrainingLog, ResumeKeepsStepsUpToTheCheckpointAndDropsATornLine) {
  const std::string path = tistsl::testing::scratch_dir("training_log") + "/log.jsonl";
  {
    TrainingLog log(path, 0);
    for (int64_t step = 1; step <= 5; ++step) log.append(record(step, false));
  }
  {
    std::ofstream torn(path, std::ios::app);
    torn << "{\"step\": 6, \"loss\"";  // a process killed mid-line
  }
  EXPECT_EQ(read_training_log(path).size(), 5u);
  TrainingLog resumed(path, 3);
  EXPECT_EQ(resumed.records().size(), 3u);
  resumed.append(record(4, false));
  const std::vector<StepRecord> records = read_training_log(path);
  ASSERT_EQ(records.size(), 4u);
  EXPECT_EQ(records.back().step, 4);
}

TEST(TrainingLog, MalformedLineInTheMiddleIsAnError) {
  const std::string path = tistsl::testing::scratch_dir("training_log_bad") + "/log.jsonl";
  {
    std::ofstream out(path);
    out << to_json_line(record(1, false)) << "\nnot json\n"
        << to_json_line(record(2, false)) << "\n";
  }
  EXPECT_THROW(read_training_log(path), std::runtime_error);
  EXPECT_TRUE(read_training_log(path + ".absent").empty());
}

TEST(TrainingLog, PlotDrawsCurvesIntoEveryPanel) {
  std::vector<StepRecord> records;
  for (int64_t step = 1; step <= 20; ++step) records.push_back(record(step, true));
  const cv::Mat plot = plot_training_curves(records, {800, 600});
  ASSERT_EQ(plot.size(), cv::Size(800, 600));
  ASSERT_EQ(plot.type(), CV_8UC3);
  const cv::Mat blank = plot_training_curves({}, {800, 600});
  // Coloured (non-grey) pixels are the curves: each of the four panels has some.
  for (const cv::Rect panel : {cv::Rect(0, 0, 400, 300), cv::Rect(400, 0, 400, 300),
                               cv::Rect(0, 300, 400, 300), cv::Rect(400, 300, 400, 300)}) {
    std::vector<cv::Mat> channels;
    cv::split(plot(panel), channels);
    cv::Mat coloured = (channels[0] != channels[2]);
    EXPECT_GT(cv::countNonZero(coloured), 20) << panel;
  }
  const std::string path = tistsl::testing::scratch_dir("training_plot") + "/curves.png";
  write_training_plot(path, records);
  EXPECT_TRUE(fs::is_regular_file(path));
  EXPECT_GT(cv::countNonZero(blank.reshape(1) != 255), 0);  // the "no steps" note
}

}  // namespace
}  // namespace tistsl::stages
