#include "stages/synth/synth_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/geometry/calibration.h"
#include "stages/io/flo.h"
#include "stages/io/pfm.h"
#include "stages/synth/synthetic_video.h"
#include "stages/video/stereo_directory.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::scratch_dir;

SynthOptions tiny_options(uint64_t seed = 3) {
  SynthOptions options;
  options.width = 64;
  options.height = 48;
  options.frames = 3;
  options.seed = seed;
  return options;
}

std::string bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Every file under `dir`, relative path -> bytes, in a fixed order.
std::vector<std::pair<std::string, std::string>> tree(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files.emplace_back(fs::relative(entry.path(), dir).string(), bytes_of(entry.path()));
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(SynthWriter, WritesTheVideoDirectoryLayout) {
  const fs::path dir = fs::path(scratch_dir("synth_writer_layout")) / "video";
  write_synthetic_video(dir.string(), tiny_options(), false);
  const std::vector<std::string> frames = {"frame_000000", "frame_000001", "frame_000002"};
  for (const std::string& name : frames) {
    const cv::Mat left =
        cv::imread((dir / "left" / (name + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(left.type(), CV_8UC3) << name;
    EXPECT_EQ(left.size(), cv::Size(64, 48));
    EXPECT_EQ(cv::imread((dir / "right" / (name + ".png")).string()).size(), cv::Size(64, 48));
    EXPECT_EQ(read_pfm((dir / "disparity" / (name + ".pfm")).string()).type(), CV_32FC1);
  }
  EXPECT_EQ(names_in(dir / "flow"),
            (std::vector<std::string>{"frame_000000.flo", "frame_000001.flo"}));
  EXPECT_EQ(names_in(dir),
            (std::vector<std::string>{"calibration.yaml", "disparity", "flow", "highlight", "left",
                                      "low_texture", "right", "synth.json"}));
  EXPECT_EQ(names_in(dir.parent_path()), std::vector<std::string>{"video"}) << "temporary left";
  const auto json = nlohmann::json::parse(bytes_of(dir / "synth.json"));
  EXPECT_EQ(json.at("seed").get<uint64_t>(), 3u);
  EXPECT_EQ(json.at("frames").get<int>(), 3);
  EXPECT_EQ(json.at("frame_names").size(), 3u);
}

TEST(SynthWriter, FilesHoldTheRenderedFrames) {
  const fs::path dir = fs::path(scratch_dir("synth_writer_content")) / "video";
  write_synthetic_video(dir.string(), tiny_options(), false);
  const SynthFrame frame = SyntheticVideo(tiny_options()).render(1);
  const cv::Mat left = cv::imread((dir / "left" / "frame_000001.png").string());
  EXPECT_EQ(cv::norm(left, frame.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(read_pfm((dir / "disparity" / "frame_000001.pfm").string()), frame.disparity,
                     cv::NORM_INF),
            0.0);
  EXPECT_EQ(
      cv::norm(read_flo((dir / "flow" / "frame_000001.flo").string()), frame.flow, cv::NORM_INF),
      0.0);
}

TEST(SynthWriter, SameSeedGivesIdenticalFilesAndAnotherSeedDifferent) {
  const fs::path root = scratch_dir("synth_writer_seed");
  write_synthetic_video((root / "a").string(), tiny_options(5), false);
  write_synthetic_video((root / "b").string(), tiny_options(5), false);
  write_synthetic_video((root / "c").string(), tiny_options(6), false);
  const auto a = tree(root / "a");
  // 3 frames of left, right, disparity and two masks; 2 flows; calibration and synth.json.
  ASSERT_EQ(a.size(), 3u * 5u + 2u + 2u);
  EXPECT_TRUE(a == tree(root / "b"));
  const auto c = tree(root / "c");
  ASSERT_EQ(c.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].first == "calibration.yaml") {
      EXPECT_EQ(a[i].second, c[i].second) << "the geometry does not depend on the seed";
    } else if (a[i].first.rfind("highlight", 0) != 0 && a[i].first.rfind("low_texture", 0) != 0) {
      // (A tiny frame's masks may be empty for both seeds.)
      EXPECT_NE(a[i].second, c[i].second) << a[i].first;
    }
  }
}

TEST(SynthWriter, CalibrationHoldsTheGeometryUsed) {
  const fs::path dir = fs::path(scratch_dir("synth_writer_calibration")) / "video";
  SynthOptions options = tiny_options();
  options.baseline_mm = 5.5;
  options.focal_px = 123.25;
  write_synthetic_video(dir.string(), options, false);
  const StereoCalibration calibration = read_calibration((dir / "calibration.yaml").string());
  EXPECT_EQ(calibration.K1.at<double>(0, 0), 123.25);
  EXPECT_EQ(calibration.K1.at<double>(1, 1), 123.25);
  EXPECT_EQ(calibration.K1.at<double>(0, 2), 31.5);
  EXPECT_EQ(calibration.K1.at<double>(1, 2), 23.5);
  EXPECT_EQ(cv::norm(calibration.K1, calibration.K2, cv::NORM_INF), 0.0);
  EXPECT_EQ(calibration.T.at<double>(0), -5.5);
  EXPECT_EQ(calibration.image_size, cv::Size(64, 48));
  EXPECT_TRUE(is_rectified(calibration));
  const StereoGeometry geometry = SyntheticVideo(options).geometry();
  EXPECT_EQ(geometry.focal_px, 123.25);
  EXPECT_EQ(geometry.baseline, 5.5);
}

TEST(SynthWriter, DirectoryReaderReadsItBackWithGroundTruth) {
  const fs::path dir = fs::path(scratch_dir("synth_writer_reader")) / "video";
  write_synthetic_video(dir.string(), tiny_options(), false);
  const SequencePtr sequence = open_stereo_directory(dir.string());
  ASSERT_EQ(sequence->size(), 3u);
  const SynthFrame expected = SyntheticVideo(tiny_options()).render(0);
  const StereoFrame frame = sequence->read(0);
  EXPECT_EQ(frame.name, "frame_000000");
  EXPECT_EQ(cv::norm(frame.left, expected.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.right, expected.right, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.disparity, expected.disparity, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(frame.flow, expected.flow, cv::NORM_INF), 0.0);
  EXPECT_TRUE(sequence->read(2).flow.empty());
  ASSERT_TRUE(sequence->geometry().has_value());
  EXPECT_NEAR(sequence->geometry()->baseline, 4.0, 1e-9);
}

TEST(SynthWriter, CompactStoresDisparityAsPng16WithoutFlow) {
  const fs::path dir = fs::path(scratch_dir("synth_writer_compact")) / "video";
  write_synthetic_video(dir.string(), tiny_options(), false, /*compact=*/true);
  EXPECT_FALSE(fs::exists(dir / "flow"));
  EXPECT_TRUE(fs::exists(dir / "disparity" / "frame_000000.png"));
  const SequencePtr sequence = open_stereo_directory(dir.string());
  const SynthFrame expected = SyntheticVideo(tiny_options()).render(1);
  const StereoFrame frame = sequence->read(1);
  EXPECT_TRUE(frame.flow.empty());
  ASSERT_FALSE(frame.disparity.empty());
  // round(256 d) / 256 is within half a step of d; the exact map is not a multiple of 1/256.
  EXPECT_LE(cv::norm(frame.disparity, expected.disparity, cv::NORM_INF), 0.5 / 256 + 1e-6);
  EXPECT_GT(cv::norm(frame.disparity, expected.disparity, cv::NORM_INF), 0.0);
}

TEST(SynthWriter, SparseLabelsWriteOnlyTheKeyframesDisparityAndNoFlow) {
  const fs::path root = scratch_dir("synth_writer_sparse");
  SynthOptions options = tiny_options();
  options.frames = 7;
  options.label_every = 3;
  write_synthetic_video((root / "every3").string(), options, false);
  EXPECT_EQ(names_in(root / "every3" / "disparity"),
            (std::vector<std::string>{"frame_000000.pfm", "frame_000003.pfm", "frame_000006.pfm"}));
  EXPECT_FALSE(fs::exists(root / "every3" / "flow"));
  EXPECT_EQ(names_in(root / "every3" / "left").size(), 7u);
  options.label_first = true;
  write_synthetic_video((root / "first").string(), options, false);
  EXPECT_EQ(names_in(root / "first" / "disparity"), std::vector<std::string>{"frame_000000.pfm"});
  const auto json = nlohmann::json::parse(bytes_of(root / "first" / "synth.json"));
  EXPECT_EQ(json.at("labelled_frames"), nlohmann::json::array({"frame_000000"}));
  // The reader sees one labelled frame among seven.
  const SequencePtr sequence = open_stereo_directory((root / "first").string());
  ASSERT_EQ(sequence->size(), 7u);
  EXPECT_FALSE(sequence->read(0).disparity.empty());
  EXPECT_TRUE(sequence->read(4).disparity.empty());
}

TEST(SynthWriter, MasksAreWrittenBesideTheFrames) {
  const fs::path dir = fs::path(scratch_dir("synth_writer_masks")) / "video";
  SynthOptions options = tiny_options();
  options.width = 160;
  options.height = 128;
  options.instruments = 2;
  write_synthetic_video(dir.string(), options, false);
  const SynthFrame frame = SyntheticVideo(options).render(1);
  for (const auto& [folder, mask] : {std::pair<std::string, cv::Mat>{"highlight", frame.highlight},
                                     {"low_texture", frame.low_texture},
                                     {"instrument", frame.instrument}}) {
    const cv::Mat written =
        cv::imread((dir / folder / "frame_000001.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(written.type(), CV_8UC1) << folder;
    EXPECT_EQ(cv::norm(written, mask, cv::NORM_INF), 0.0) << folder;
  }
  EXPECT_GT(cv::countNonZero(frame.instrument), 0);
}

TEST(SynthWriter, RefusesANonEmptyDirectoryUnlessForced) {
  const fs::path dir = scratch_dir("synth_writer_force");
  std::ofstream(dir / "keep.txt") << "user data";
  try {
    write_synthetic_video(dir.string(), tiny_options(), false);
    FAIL() << "a non-empty directory was overwritten";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(dir.string()), std::string::npos) << message;
    EXPECT_NE(message.find("not empty"), std::string::npos) << message;
  }
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"keep.txt"});
  write_synthetic_video(dir.string(), tiny_options(), true);
  EXPECT_FALSE(fs::exists(dir / "keep.txt"));
  EXPECT_TRUE(fs::exists(dir / "synth.json"));
  for (const std::string& name : names_in(dir.parent_path())) {
    EXPECT_NE(name.rfind(dir.filename().string() + ".", 0), 0u) << "left behind: " << name;
  }
}

TEST(SynthWriter, FillsAnEmptyDirectoryAndAcceptsATrailingSlash) {
  const fs::path dir = scratch_dir("synth_writer_empty");
  write_synthetic_video(dir.string() + "/", tiny_options(), false);
  EXPECT_TRUE(fs::exists(dir / "left" / "frame_000002.png"));
}

TEST(SynthWriter, BadOptionsWriteNothing) {
  const fs::path root = scratch_dir("synth_writer_bad");
  SynthOptions options = tiny_options();
  options.frames = 0;
  EXPECT_THROW(write_synthetic_video((root / "video").string(), options, false),
               std::invalid_argument);
  EXPECT_TRUE(names_in(root).empty());
}

}  // namespace
}  // namespace tistsl::stages
