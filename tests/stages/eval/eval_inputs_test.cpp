// Listing evaluation folders and reading disparity files by extension.
#include "stages/eval/eval_inputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "stages/video/image_sequence.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

void touch(const fs::path& path) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "x";
}

TEST(NaturalLess, OrdersEvaluationFileNames) {
  EXPECT_TRUE(natural_less("f2.pfm", "f10.pfm"));
  EXPECT_FALSE(natural_less("f10.pfm", "f2.pfm"));
  EXPECT_TRUE(natural_less("a9b", "a10b"));
  EXPECT_TRUE(natural_less("000001.pfm", "000002.pfm"));
  EXPECT_TRUE(natural_less("1.pfm", "01.pfm"));  // equal values: fewer zeros first
  EXPECT_TRUE(natural_less("abc", "abd"));
  EXPECT_TRUE(natural_less("ab", "abc"));
  EXPECT_FALSE(natural_less("same", "same"));
}

TEST(ListFileSequences, SubFoldersAreSequencesInNaturalOrder) {
  const fs::path root = tistsl::testing::scratch_dir("eval_inputs_sub");
  touch(root / "seq10/f1.pfm");
  touch(root / "seq2/f10.pfm");
  touch(root / "seq2/f9.PFM");
  touch(root / "seq2/.hidden.pfm");
  touch(root / "seq2/notes.txt");
  touch(root / "empty/readme.md");
  const std::vector<FileSequence> sequences =
      list_file_sequences(root.string(), kDisparityExtensions, "prediction");
  ASSERT_EQ(sequences.size(), 2u);
  EXPECT_EQ(sequences[0].name, "seq2");
  EXPECT_FALSE(sequences[0].direct);
  ASSERT_EQ(sequences[0].files.size(), 2u);
  EXPECT_EQ(fs::path(sequences[0].files[0]).filename(), "f9.PFM");
  EXPECT_EQ(sequences[1].name, "seq10");
}

TEST(ListFileSequences, FramesDirectlyInTheFolderAreOneSequence) {
  const fs::path root = tistsl::testing::scratch_dir("eval_inputs_direct") + "/clip_a/";
  touch(root / "0.flo");
  touch(root / "sub/1.flo");
  const std::vector<FileSequence> sequences =
      list_file_sequences(root.string(), kFlowExtensions, "flow");
  ASSERT_EQ(sequences.size(), 1u);
  EXPECT_EQ(sequences[0].name, "clip_a");
  EXPECT_TRUE(sequences[0].direct);
  EXPECT_EQ(sequences[0].files.size(), 1u);
}

TEST(ListFileSequences, NamesTheFolderInErrors) {
  const std::string root = tistsl::testing::scratch_dir("eval_inputs_errors");
  try {
    list_file_sequences(root + "/missing", kDisparityExtensions, "ground-truth");
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(std::string(error.what()),
              "ground-truth folder '" + root + "/missing': not a folder");
  }
  touch(fs::path(root) / "a/readme.txt");
  EXPECT_THROW(list_file_sequences(root, kDisparityExtensions, "prediction"), std::runtime_error);
}

TEST(ReadDisparityFile, ReadsEachFormatKeepingValues) {
  const std::string dir = tistsl::testing::scratch_dir("eval_inputs_read");
  const cv::Mat values = (cv::Mat_<float>(1, 3) << -2.5f, 0.0f, 40.25f);
  write_pfm(dir + "/d.pfm", values);
  write_float_tiff(dir + "/d.tiff", values);
  write_png16_disparity(dir + "/d.png", values);
  EXPECT_EQ(cv::norm(read_disparity_file(dir + "/d.pfm"), values, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(read_disparity_file(dir + "/d.tiff"), values, cv::NORM_INF), 0.0);
  const cv::Mat png = read_disparity_file(dir + "/d.png");  // negative -> 0 (unknown) in PNG16
  EXPECT_FLOAT_EQ(png.at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(png.at<float>(0, 2), 40.25f);
  EXPECT_THROW(read_disparity_file(dir + "/d.exr"), std::runtime_error);
  EXPECT_THROW(read_disparity_file(dir + "/missing.pfm"), std::runtime_error);
  write_pfm(dir + "/rgb.pfm", cv::Mat(1, 1, CV_32FC3, cv::Scalar(1, 2, 3)));
  EXPECT_THROW(read_disparity_file(dir + "/rgb.pfm"), std::runtime_error);
}

}  // namespace
}  // namespace tistsl::stages
