// The Hamlyn adapter end to end on a miniature rectified release built from synthetic frames:
// depth in mm -> disparity f * B / depth, the valid range, the baseline sources, the first-N
// option and the errors.
#include "stages/datasets/hamlyn.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::random_texture;
using testing::shift_left;
using testing::write_image;
using testing::write_text;

const cv::Size kSize(64, 32);
constexpr int kShift = 4;           // px
constexpr double kFocal = 100.0;    // px
constexpr double kBaseline = 5.0;   // mm
constexpr uint16_t kDepthMm = 125;  // = kFocal * kBaseline / kShift

std::string frame_name(int i) {
  char name[16];
  std::snprintf(name, sizeof(name), "%010d", i);
  return name;
}

// rectifiedXX with `frames` frames, depth for all but the last, unknown (0) and too-far (400 mm)
// depth in row 0.
void write_sequence(const std::string& dir, int frames, const std::string& intrinsics) {
  for (int i = 0; i < frames; ++i) {
    const cv::Mat image = random_texture(kSize, 10 + i);
    write_image(dir + "/image01/" + frame_name(i) + ".jpg", image);
    write_image(dir + "/image02/" + frame_name(i) + ".jpg", shift_left(image, kShift));
    if (i + 1 == frames) continue;
    cv::Mat depth(kSize, CV_16UC1, cv::Scalar(kDepthMm));
    depth.at<uint16_t>(0, 0) = 0;
    depth.at<uint16_t>(0, 1) = 400;
    write_image(dir + "/depth01/" + frame_name(i) + ".png", depth);
  }
  write_text(dir + "/intrinsics.txt", intrinsics);
}

const char* const kK = "100 0 32\n0 100 16\n0 0 1\n";
const char* const kP = "100 0 32 -500\n0 100 16 0\n0 0 1 0\n";  // -f * B = -500

TEST(Hamlyn, DepthBecomesDisparityWithTheGivenBaseline) {
  const std::string root = tistsl::testing::scratch_dir("hamlyn_release");
  write_sequence(root + "/rectified01", 3, kK);
  EXPECT_TRUE(looks_like_hamlyn(root));
  HamlynOptions options;
  options.baseline_mm = kBaseline;
  Dataset dataset = open_hamlyn(root, options);
  EXPECT_EQ(dataset.kind, "hamlyn");
  ASSERT_EQ(dataset.sequences.size(), 1u);
  StereoSequence& sequence = *dataset.sequences[0].sequence;
  EXPECT_EQ(sequence.name(), "rectified01");
  EXPECT_EQ(sequence.size(), 3u);
  EXPECT_EQ(dataset.sequences[0].labelled, (std::vector<std::size_t>{0, 1}));
  const StereoFrame frame = sequence.read(1);
  EXPECT_EQ(frame.name, "0000000001");
  EXPECT_FLOAT_EQ(frame.disparity.at<float>(10, 10), static_cast<float>(kShift));
  EXPECT_EQ(frame.disparity.at<float>(0, 0), 0.0f);  // depth 0: unknown
  EXPECT_EQ(frame.disparity.at<float>(0, 1), 0.0f);  // 400 mm: outside 1..300
  const testing::WarpErrors errors = testing::warp_errors(frame);
  EXPECT_GT(errors.ratio(), 3.0) << errors.warped << " vs " << errors.zero;
  ASSERT_TRUE(sequence.geometry().has_value());
  EXPECT_DOUBLE_EQ(sequence.geometry()->focal_px, kFocal);
  EXPECT_DOUBLE_EQ(sequence.geometry()->baseline, kBaseline);
  EXPECT_EQ(clips(dataset, 3, 1).size(), 1u);
}

TEST(Hamlyn, BaselineFromA3x4IntrinsicsAndFirstFramesOption) {
  const std::string root = tistsl::testing::scratch_dir("hamlyn_p") + "/rectified07";
  write_sequence(root, 4, kP);
  HamlynOptions options;
  options.max_frames = 2;
  Dataset dataset = open_hamlyn(root, options);  // root is the sequence itself
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "rectified07");
  EXPECT_EQ(dataset.sequences[0].sequence->size(), 2u);
  EXPECT_DOUBLE_EQ(dataset.sequences[0].sequence->geometry()->baseline, kBaseline);
  EXPECT_FLOAT_EQ(dataset.sequences[0].sequence->read(0).disparity.at<float>(5, 5), kShift);
}

TEST(Hamlyn, SelectsSequencesByName) {
  const std::string root = tistsl::testing::scratch_dir("hamlyn_select");
  write_sequence(root + "/rectified01", 2, kP);
  write_sequence(root + "/rectified02", 2, kP);
  HamlynOptions options;
  options.sequences = {"rectified02"};
  Dataset dataset = open_hamlyn(root, options);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "rectified02");
  options.sequences = {"rectified09"};
  EXPECT_THROW(open_hamlyn(root, options), std::runtime_error);
}

void expect_error(const std::string& root, const std::string& needle,
                  const HamlynOptions& options = {}) {
  try {
    open_hamlyn(root, options);
    FAIL() << "expected an error containing " << needle;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Hamlyn, BadLayoutsThrowOneLineNamingTheRoot) {
  const std::string empty = tistsl::testing::scratch_dir("hamlyn_empty");
  expect_error(empty, "Hamlyn dataset '" + empty + "': no rectifiedXX folder");
  EXPECT_FALSE(looks_like_hamlyn(empty));
  const std::string no_baseline = tistsl::testing::scratch_dir("hamlyn_nobaseline");
  write_sequence(no_baseline + "/rectified01", 2, kK);
  expect_error(no_baseline, "has depth01/ but no baseline");
  const std::string counts = tistsl::testing::scratch_dir("hamlyn_counts");
  write_sequence(counts + "/rectified01", 2, kP);
  std::filesystem::remove(counts + "/rectified01/image02/" + frame_name(1) + ".jpg");
  expect_error(counts, "image01/ has 2 frames but image02/ has 1");
  const std::string bad = tistsl::testing::scratch_dir("hamlyn_badintrinsics");
  write_sequence(bad + "/rectified01", 2, "100 0 32\n0 100\n");
  expect_error(bad, "intrinsics.txt' must hold a 3x3 K or a 3x4 P");
  std::filesystem::remove(bad + "/rectified01/intrinsics.txt");
  expect_error(bad, "cannot open '" + bad + "/rectified01/intrinsics.txt'");
  HamlynOptions negative;
  negative.baseline_mm = -1.0;
  EXPECT_THROW(open_hamlyn(bad, negative), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
