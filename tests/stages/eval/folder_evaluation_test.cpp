// Pairing prediction, ground-truth, flow and confidence folders, and their one-line errors.
#include "stages/eval/folder_evaluation.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "stages/io/flo.h"
#include "stages/io/pfm.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

void write_frames(const fs::path& dir, int count, float value, cv::Size size = {6, 4}) {
  fs::create_directories(dir);
  for (int i = 0; i < count; ++i) {
    write_pfm((dir / (std::to_string(i) + ".pfm")).string(),
              cv::Mat(size, CV_32FC1, cv::Scalar(value + i)));
  }
}

std::string error_of(const std::function<void()>& run) {
  try {
    run();
  } catch (const std::exception& error) {
    return error.what();
  }
  return "";
}

TEST(MatchSequenceFiles, PairsSequencesAndEvaluatesThem) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_ok");
  write_frames(root / "pred/a", 3, 11);
  write_frames(root / "gt/a", 3, 10);
  write_frames(root / "pred/b", 2, 10);
  write_frames(root / "gt/b", 2, 10);
  fs::create_directories(root / "flow/a");
  fs::create_directories(root / "flow/b");
  for (const char* name : {"a/0.flo", "a/1.flo", "b/0.flo"}) {
    write_flo((root / "flow" / name).string(), cv::Mat(4, 6, CV_32FC2, cv::Scalar(0, 0)));
  }
  const std::vector<SequenceFiles> files = match_sequence_files(
      (root / "pred").string(), (root / "gt").string(), (root / "flow").string());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].flows.size(), 2u);
  std::size_t observed = 0;
  const EvaluationResult result = evaluate_sequence_files(
      files, {},
      [&](const SequenceFiles&, std::size_t, const cv::Mat&, const cv::Mat&) { ++observed; });
  EXPECT_EQ(observed, 5u);
  EXPECT_DOUBLE_EQ(result.sequences[0].values.epe_px, 1.0);
  EXPECT_DOUBLE_EQ(result.sequences[0].values.tepe_px, 0.0);
  EXPECT_DOUBLE_EQ(result.summary.epe_px, 0.5);
}

TEST(MatchSequenceFiles, FramesGivenDirectlyFormOneSequence) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_direct");
  write_frames(root / "out/disparity", 2, 10);
  write_frames(root / "data/gt", 2, 10);
  const std::vector<SequenceFiles> files =
      match_sequence_files((root / "out/disparity").string(), (root / "data/gt").string());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].name, "disparity");
}

TEST(MatchSequenceFiles, OneLineErrorsForMismatchedFolders) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_errors");
  write_frames(root / "pred/a", 2, 10);
  write_frames(root / "pred/b", 2, 10);
  write_frames(root / "gt/a", 2, 10);
  write_frames(root / "gt/c", 2, 10);
  write_frames(root / "gt2/a", 2, 10);
  write_frames(root / "gt2/b", 3, 10);
  const std::string pred = (root / "pred").string();
  EXPECT_EQ(error_of([&] { match_sequence_files(pred, (root / "gt").string()); }),
            "predictions and ground truth hold different sequences: predictions [a, b], "
            "ground truth [a, c]");
  EXPECT_EQ(error_of([&] { match_sequence_files(pred, (root / "gt2").string()); }),
            "sequence 'b': 2 predictions but 3 ground-truth frames");
  write_frames(root / "pred3/a", 3, 10);
  write_frames(root / "gt3/a", 3, 10);
  fs::create_directories(root / "flow3/a");
  write_flo((root / "flow3/a/0.flo").string(), cv::Mat(4, 6, CV_32FC2, cv::Scalar(0, 0)));
  EXPECT_EQ(error_of([&] {
              match_sequence_files((root / "pred3").string(), (root / "gt3").string(),
                                   (root / "flow3").string());
            }),
            "sequence 'a': 1 flow files but 3 frames need 2");
}

TEST(EvaluateSequenceFiles, SizeMismatchNamesBothFiles) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_size");
  write_frames(root / "pred/a", 2, 10, {6, 4});
  write_frames(root / "gt/a", 1, 10, {6, 4});
  write_pfm((root / "gt/a/1.pfm").string(), cv::Mat(5, 6, CV_32FC1, cv::Scalar(10)));
  const std::vector<SequenceFiles> files =
      match_sequence_files((root / "pred").string(), (root / "gt").string());
  const std::string message = error_of([&] { evaluate_sequence_files(files, {}); });
  EXPECT_EQ(message, "sequence 'a' frame 1: prediction '" + (root / "pred/a/1.pfm").string() +
                         "' is 6x4 but ground truth '" + (root / "gt/a/1.pfm").string() +
                         "' is 6x5");
}

TEST(EvaluateSequenceFiles, UnreadableFileIsNamed) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_unreadable");
  write_frames(root / "pred/a", 1, 10);
  fs::create_directories(root / "gt/a");
  std::ofstream((root / "gt/a/0.pfm").string()) << "not a pfm";
  const std::vector<SequenceFiles> files =
      match_sequence_files((root / "pred").string(), (root / "gt").string());
  const std::string message = error_of([&] { evaluate_sequence_files(files, {}); });
  EXPECT_NE(message.find("'" + (root / "gt/a/0.pfm").string() + "'"), std::string::npos) << message;
}

EvaluationOptions with_confidence() {
  EvaluationOptions options;
  options.confidence = ConfidenceOptions{};
  return options;
}

TEST(MatchConfidenceFiles, PairsFramesByNameInEveryFormat) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_confidence");
  write_frames(root / "pred/a", 3, 10);  // 0.pfm 10 px, 1.pfm 11 px, 2.pfm 12 px
  write_frames(root / "gt/a", 3, 10);
  write_pfm((root / "gt/a/1.pfm").string(), cv::Mat(4, 6, CV_32FC1, cv::Scalar(15)));  // bad
  fs::create_directories(root / "conf/a");
  cv::imwrite((root / "conf/a/0.png").string(), cv::Mat(4, 6, CV_16UC1, cv::Scalar(65535)));
  write_pfm((root / "conf/a/1.pfm").string(), cv::Mat(4, 6, CV_32FC1, cv::Scalar(0.25)));
  cv::imwrite((root / "conf/a/2.png").string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(255)));
  cv::imwrite((root / "conf/a/10.png").string(), cv::Mat(1, 1, CV_8UC1));  // no such frame
  std::vector<SequenceFiles> files =
      match_sequence_files((root / "pred").string(), (root / "gt").string());
  match_confidence_files((root / "conf").string(), &files);
  ASSERT_EQ(files[0].confidences.size(), 3u);
  EXPECT_EQ(files[0].confidences[1], (root / "conf/a/1.pfm").string());
  const EvaluationResult result = evaluate_sequence_files(files, with_confidence());
  ASSERT_TRUE(result.has_confidence);
  const ConfidenceValues& values = result.sequences[0].confidence;
  EXPECT_EQ(values.pixels, 72u);
  EXPECT_DOUBLE_EQ(values.auroc, 1.0);  // frame 1 is the bad one and the only one with W < 1
  EXPECT_NEAR(values.mean, 2.25 / 3.0, 1e-7);
  EXPECT_DOUBLE_EQ(values.error_pct, 100.0 / 3.0);
  EXPECT_DOUBLE_EQ(result.confidence.mean, values.mean);
  // Without the option the files are not read.
  EXPECT_FALSE(evaluate_sequence_files(files, {}).has_confidence);
}

TEST(MatchConfidenceFiles, FramesGivenDirectlyBelongToTheOneSequence) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_confidence_direct");
  write_frames(root / "pred/clip", 2, 10);
  write_frames(root / "gt/clip", 2, 10);
  fs::create_directories(root / "run/confidence");
  for (const char* name : {"0.png", "1.png"}) {
    cv::imwrite((root / "run/confidence" / name).string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(0)));
  }
  std::vector<SequenceFiles> files =
      match_sequence_files((root / "pred").string(), (root / "gt").string());
  match_confidence_files((root / "run/confidence").string(), &files);
  EXPECT_EQ(files[0].confidences.size(), 2u);
}

TEST(MatchConfidenceFiles, OneLineErrorsNameTheFileAndTheRule) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_confidence_errors");
  write_frames(root / "pred/a", 2, 10);
  write_frames(root / "gt/a", 2, 10);
  const std::vector<SequenceFiles> files =
      match_sequence_files((root / "pred").string(), (root / "gt").string());
  const auto match = [&](const std::string& folder) {
    std::vector<SequenceFiles> copy = files;
    return error_of([&] { match_confidence_files((root / folder).string(), &copy); });
  };
  write_frames(root / "other/b", 2, 0.5f);
  EXPECT_EQ(match("other"),
            "confidence folder '" + (root / "other").string() + "': no sequence 'a'");
  fs::create_directories(root / "gaps/a");
  write_pfm((root / "gaps/a/0.pfm").string(), cv::Mat(4, 6, CV_32FC1, cv::Scalar(0.5)));
  EXPECT_EQ(match("gaps"), "sequence 'a' frame 1: no confidence file '" +
                               (root / "gaps/a/1").string() + ".png' or '.pfm' for prediction '" +
                               (root / "pred/a/1.pfm").string() + "'");
  write_frames(root / "twice/a", 2, 0.5f);
  cv::imwrite((root / "twice/a/0.png").string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(0)));
  EXPECT_NE(match("twice").find("sequence 'a' frame 0: confidence files '"), std::string::npos)
      << match("twice");
  EXPECT_NE(match("missing").find("confidence folder '"), std::string::npos);
  // Evaluating confidence needs the files matched first.
  EXPECT_EQ(error_of([&] { evaluate_sequence_files(files, with_confidence()); }),
            "sequence 'a': confidence is evaluated but 0 confidence files for 2 predictions");
}

TEST(EvaluateSequenceFiles, ConfidenceSizeMismatchNamesBothFiles) {
  const fs::path root = tistsl::testing::scratch_dir("folder_eval_confidence_size");
  write_frames(root / "pred/a", 1, 10);
  write_frames(root / "gt/a", 1, 10);
  fs::create_directories(root / "conf/a");
  cv::imwrite((root / "conf/a/0.png").string(), cv::Mat(3, 6, CV_16UC1, cv::Scalar(0)));
  std::vector<SequenceFiles> files =
      match_sequence_files((root / "pred").string(), (root / "gt").string());
  match_confidence_files((root / "conf").string(), &files);
  EXPECT_EQ(error_of([&] { evaluate_sequence_files(files, with_confidence()); }),
            "sequence 'a' frame 0: confidence '" + (root / "conf/a/0.png").string() +
                "' is 6x3 but ground truth '" + (root / "gt/a/0.pfm").string() + "' is 6x4");
}

}  // namespace
}  // namespace tistsl::stages
