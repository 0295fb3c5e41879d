// Listing evaluation folders and reading disparity and confidence files by extension.
#include "stages/eval/eval_inputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "stages/post/writers.h"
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

std::string read_error(const std::string& path) {
  try {
    read_confidence_file(path);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

TEST(ReadConfidenceFile, ScalesEightAndSixteenBitPngs) {
  const std::string dir = tistsl::testing::scratch_dir("eval_inputs_confidence_png");
  const cv::Mat v8 = (cv::Mat_<uint8_t>(1, 4) << 0, 1, 128, 255);
  const cv::Mat v16 = (cv::Mat_<uint16_t>(1, 4) << 0, 1, 32768, 65535);
  cv::imwrite(dir + "/w8.png", v8);
  cv::imwrite(dir + "/w16.png", v16);
  const cv::Mat w8 = read_confidence_file(dir + "/w8.png");
  const cv::Mat w16 = read_confidence_file(dir + "/w16.png");
  ASSERT_EQ(w8.type(), CV_32FC1);
  ASSERT_EQ(w16.type(), CV_32FC1);
  const double expected8[] = {0.0, 1.0 / 255.0, 128.0 / 255.0, 1.0};
  const double expected16[] = {0.0, 1.0 / 65535.0, 32768.0 / 65535.0, 1.0};
  for (int x = 0; x < 4; ++x) {
    EXPECT_EQ(w8.at<float>(0, x), static_cast<float>(expected8[x])) << x;
    EXPECT_EQ(w16.at<float>(0, x), static_cast<float>(expected16[x])) << x;
  }
}

TEST(ReadConfidenceFile, ReadsBackWhatInferWritesToConfidence) {
  const std::string out = tistsl::testing::scratch_dir("eval_inputs_confidence_infer");
  FrameResult result;
  result.frame.name = "frame_000004";
  result.confidence = (cv::Mat_<float>(1, 5) << 0.0f, 0.123456f, 0.5f, 0.999f, 1.0f);
  const std::unique_ptr<SinkStage> writer = create_confidence_writer(out);
  writer->begin({});
  writer->consume(result);
  writer->finish();
  const cv::Mat read = read_confidence_file(out + "/confidence/frame_000004.png");
  ASSERT_EQ(read.size(), result.confidence.size());
  EXPECT_LE(cv::norm(read, result.confidence, cv::NORM_INF), 0.5 / 65535.0 + 1e-7);
  EXPECT_EQ(read.at<float>(0, 4), 1.0f);
}

TEST(ReadConfidenceFile, AcceptsPfmOnlyWithinTheUnitInterval) {
  const std::string dir = tistsl::testing::scratch_dir("eval_inputs_confidence_pfm");
  const cv::Mat values = (cv::Mat_<float>(2, 2) << 0.0f, 0.25f, 0.75f, 1.0f);
  write_pfm(dir + "/ok.pfm", values);
  EXPECT_EQ(cv::norm(read_confidence_file(dir + "/ok.pfm"), values, cv::NORM_INF), 0.0);
  write_pfm(dir + "/high.pfm", (cv::Mat_<float>(2, 2) << 0.0f, 0.5f, 1.5f, 1.0f));
  EXPECT_EQ(read_error(dir + "/high.pfm"),
            "confidence '" + dir + "/high.pfm': values must be finite and within [0, 1], got " +
                "1.500000 at (0, 1)");
  write_pfm(dir + "/negative.pfm", cv::Mat(1, 1, CV_32FC1, cv::Scalar(-0.01)));
  EXPECT_NE(read_error(dir + "/negative.pfm").find("'" + dir + "/negative.pfm'"),
            std::string::npos);
  write_pfm(dir + "/nan.pfm", cv::Mat(1, 1, CV_32FC1, cv::Scalar(std::nan(""))));
  EXPECT_NE(read_error(dir + "/nan.pfm").find("within [0, 1], got nan"), std::string::npos);
  write_pfm(dir + "/rgb.pfm", cv::Mat(1, 1, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5)));
  EXPECT_EQ(read_error(dir + "/rgb.pfm"),
            "confidence '" + dir + "/rgb.pfm': must have 1 channel, has 3");
}

TEST(ReadConfidenceFile, NamesTheFileAndTheRule) {
  const std::string dir = tistsl::testing::scratch_dir("eval_inputs_confidence_bad");
  cv::imwrite(dir + "/rgb.png", cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_EQ(read_error(dir + "/rgb.png"),
            "confidence '" + dir + "/rgb.png': must have 1 channel, has 3");
  EXPECT_EQ(read_error(dir + "/w.tiff"),
            "confidence '" + dir + "/w.tiff': extension must be .png or .pfm");
  EXPECT_EQ(read_error(dir + "/missing.png"),
            "confidence '" + dir + "/missing.png': cannot open file");
  std::ofstream(dir + "/garbage.png") << "not a png";
  EXPECT_NE(read_error(dir + "/garbage.png").find("'" + dir + "/garbage.png'"), std::string::npos);
}

}  // namespace
}  // namespace tistsl::stages
