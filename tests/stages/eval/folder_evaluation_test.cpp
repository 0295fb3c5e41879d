// Pairing prediction, ground-truth and flow folders, and their one-line errors.
#include "stages/eval/folder_evaluation.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

}  // namespace
}  // namespace tistsl::stages
