// The common dataset type, its reference lists, the file-backed sequence and the layout helpers.
#include "stages/datasets/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "stages/datasets/file_pair_sequence.h"
#include "stages/datasets/layout.h"
#include "stages/io/pfm.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::random_texture;
using testing::write_image;

// A sequence of `size` frames written to `dir`, frames listed in `labelled` with a PFM of value i.
std::unique_ptr<FilePairSequence> make_sequence(const std::string& dir, const std::string& name,
                                                std::size_t size,
                                                const std::vector<std::size_t>& labelled) {
  std::vector<FilePair> frames;
  for (std::size_t i = 0; i < size; ++i) {
    const std::string stem = name + "_" + std::to_string(i);
    FilePair pair{stem, dir + "/" + stem + "_l.png", dir + "/" + stem + "_r.png", ""};
    write_image(pair.left, random_texture({16, 8}, i));
    write_image(pair.right, random_texture({16, 8}, i + 100));
    if (std::find(labelled.begin(), labelled.end(), i) != labelled.end()) {
      pair.disparity = dir + "/" + stem + ".pfm";
      write_pfm(pair.disparity, cv::Mat(8, 16, CV_32FC1, cv::Scalar(static_cast<float>(i + 1))));
    }
    frames.push_back(pair);
  }
  FilePairOptions options;
  options.read_disparity = [](const std::string& path) { return read_pfm(path); };
  return std::make_unique<FilePairSequence>(name, frames, options);
}

Dataset make_dataset(const std::string& dir) {
  Dataset dataset;
  dataset.kind = "test";
  dataset.root = dir;
  dataset.sequences.push_back(to_dataset_sequence(make_sequence(dir, "a", 6, {0, 5})));
  dataset.sequences.push_back(to_dataset_sequence(make_sequence(dir, "b", 1, {0})));
  dataset.sequences.push_back(to_dataset_sequence(make_sequence(dir, "c", 4, {})));
  return dataset;
}

TEST(Dataset, LabelledFramesListEveryFrameWithGroundTruth) {
  Dataset dataset = make_dataset(tistsl::testing::scratch_dir("dataset_labelled"));
  const std::vector<FrameRef> frames = labelled_frames(dataset);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].sequence, 0u);
  EXPECT_EQ(frames[0].index, 0u);
  EXPECT_EQ(frames[1].sequence, 0u);
  EXPECT_EQ(frames[1].index, 5u);
  EXPECT_EQ(frames[2].sequence, 1u);
  for (const FrameRef& ref : frames) {
    const StereoFrame frame = read_frame(dataset, ref);
    ASSERT_FALSE(frame.disparity.empty());
    EXPECT_FLOAT_EQ(frame.disparity.at<float>(0, 0), static_cast<float>(ref.index + 1));
  }
  EXPECT_EQ(frame_count(dataset), 11u);
  EXPECT_NE(describe(dataset).find("3 sequences, 11 frames, 3 labelled"), std::string::npos)
      << describe(dataset);
}

TEST(Dataset, ClipsAreConsecutiveFramesOfLongEnoughSequences) {
  Dataset dataset = make_dataset(tistsl::testing::scratch_dir("dataset_clips"));
  const std::vector<ClipRef> overlapping = clips(dataset, 4, 1);
  // a: starts 0, 1, 2; b: too short; c: start 0.
  ASSERT_EQ(overlapping.size(), 4u);
  EXPECT_EQ(overlapping[2].first, 2u);
  EXPECT_EQ(overlapping[3].sequence, 2u);
  EXPECT_EQ(clips(dataset, 4, 4).size(), 2u);
  EXPECT_EQ(clips(dataset, 1, 1).size(), 11u);
  const std::vector<StereoFrame> frames = read_clip(dataset, overlapping[2]);
  ASSERT_EQ(frames.size(), 4u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index, 2 + i);
    EXPECT_EQ(frames[i].sequence, "a");
    EXPECT_EQ(frames[i].name, "a_" + std::to_string(2 + i));
  }
  EXPECT_FALSE(frames[3].disparity.empty());  // frame 5 is labelled
  EXPECT_TRUE(frames[0].disparity.empty());
}

TEST(Dataset, BadReferencesAndArgumentsThrow) {
  Dataset dataset = make_dataset(tistsl::testing::scratch_dir("dataset_bad"));
  EXPECT_THROW(clips(dataset, 0, 1), std::invalid_argument);
  EXPECT_THROW(clips(dataset, 4, 0), std::invalid_argument);
  EXPECT_THROW(read_frame(dataset, {7, 0}), std::out_of_range);
  EXPECT_THROW(read_frame(dataset, {0, 6}), std::out_of_range);
  EXPECT_THROW(read_clip(dataset, {0, 4, 4}), std::out_of_range);
}

TEST(FilePairSequence, ReadsFramesAndCleansGroundTruth) {
  const std::string dir = tistsl::testing::scratch_dir("file_pair_clean");
  const cv::Mat left = random_texture({12, 6}, 1);
  write_image(dir + "/l.png", left);
  write_image(dir + "/r.png", random_texture({12, 6}, 2));
  cv::Mat truth(6, 12, CV_32FC1, cv::Scalar(3.5f));
  truth.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
  truth.at<float>(0, 1) = std::numeric_limits<float>::infinity();
  truth.at<float>(0, 2) = -2.0f;
  write_pfm(dir + "/d.pfm", truth);
  FilePairOptions options;
  options.read_disparity = [](const std::string& path) { return read_pfm(path); };
  FilePairSequence sequence("s", {{"f", dir + "/l.png", dir + "/r.png", dir + "/d.pfm"}}, options);
  EXPECT_EQ(sequence.image_size(), cv::Size(12, 6));
  EXPECT_EQ(sequence.labelled(), std::vector<std::size_t>{0});
  const StereoFrame frame = sequence.read(0);
  EXPECT_EQ(frame.left.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(frame.left, left, cv::NORM_INF), 0.0);
  EXPECT_EQ(frame.disparity.at<float>(0, 0), 0.0f);
  EXPECT_EQ(frame.disparity.at<float>(0, 1), 0.0f);
  EXPECT_EQ(frame.disparity.at<float>(0, 2), 0.0f);
  EXPECT_EQ(frame.disparity.at<float>(0, 3), 3.5f);
  EXPECT_THROW(sequence.read(1), std::out_of_range);
}

void expect_read_error(FilePairSequence& sequence, const std::string& needle) {
  try {
    sequence.read(0);
    FAIL() << "expected an error containing " << needle;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(FilePairSequence, BadFramesThrowNamingTheFile) {
  const std::string dir = tistsl::testing::scratch_dir("file_pair_bad");
  write_image(dir + "/l.png", random_texture({12, 6}, 1));
  write_image(dir + "/small.png", random_texture({10, 6}, 2));
  { std::ofstream(dir + "/broken.png") << "not a png"; }
  FilePairSequence missing("s", {{"f", dir + "/l.png", dir + "/none.png", ""}});
  expect_read_error(missing, "image '" + dir + "/none.png': ");
  FilePairSequence broken("s", {{"f", dir + "/l.png", dir + "/broken.png", ""}});
  expect_read_error(broken, "image '" + dir + "/broken.png': ");
  FilePairSequence sizes("s", {{"f", dir + "/l.png", dir + "/small.png", ""}});
  expect_read_error(sizes, "is 10x6 but the left image");
  FilePairOptions options;
  options.read_disparity = [](const std::string&) { return cv::Mat(3, 3, CV_32FC1); };
  FilePairSequence truth("s", {{"f", dir + "/l.png", dir + "/l.png", dir + "/d"}}, options);
  expect_read_error(truth, "ground truth '" + dir + "/d': must be a CV_32FC1 12x6");
  EXPECT_THROW(FilePairSequence("s", {}), std::invalid_argument);
  EXPECT_THROW(FilePairSequence("s", {{"f", "", "r", ""}}), std::invalid_argument);
  EXPECT_THROW(FilePairSequence("s", {{"f", "l", "r", "d"}}), std::invalid_argument);
}

TEST(DatasetLayout, NumberedNamesAndNaturalListing) {
  const std::string dir = tistsl::testing::scratch_dir("dataset_listing");
  for (const char* name : {"f10.png", "f9.PNG", "f1.png", "f5.jpg"}) {
    write_image(dir + "/" + name, random_texture({2, 2}, 0));
  }
  std::filesystem::create_directories(dir + "/d10");
  std::filesystem::create_directories(dir + "/d2");
  const std::vector<std::filesystem::path> files = list_files(dir, {".png"});
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].filename(), "f1.png");
  EXPECT_EQ(files[1].filename(), "f9.PNG");
  EXPECT_EQ(files[2].filename(), "f10.png");
  const std::vector<std::filesystem::path> dirs = list_dirs(dir);
  ASSERT_EQ(dirs.size(), 2u);
  EXPECT_EQ(dirs[0].filename(), "d2");
  EXPECT_EQ(relative_name(dir, dirs[1]), "d10");
  EXPECT_EQ(relative_name(dir + "/d2/", dir + "/d2"), "d2");
  EXPECT_TRUE(list_files(dir + "/none", {".png"}).empty());
  EXPECT_EQ(numbered_name("dataset_12", "dataset_"), 12);
  EXPECT_FALSE(numbered_name("dataset_x", "dataset_").has_value());
  EXPECT_FALSE(numbered_name("dataset_", "dataset_").has_value());
}

TEST(DatasetLayout, ParsesNumberLists) {
  EXPECT_EQ(parse_numbers("[1 0 2.5; 0 1 -3; 0 0 1]"),
            (std::vector<double>{1, 0, 2.5, 0, 1, -3, 0, 0, 1}));
  EXPECT_EQ(parse_numbers(" 4,5\n6 "), (std::vector<double>{4, 5, 6}));
  EXPECT_TRUE(parse_numbers("1 2 x").empty());
  EXPECT_TRUE(parse_numbers("").empty());
}

TEST(DatasetLayout, RectifiedGeometryGivesDepthWithDoffs) {
  const StereoGeometry geometry = rectified_geometry(1000.0, 320.0, 240.0, 50.0, 10.0);
  EXPECT_DOUBLE_EQ(geometry.focal_px, 1000.0);
  EXPECT_DOUBLE_EQ(geometry.baseline, 50.0);
  // depth = f * B / (d + doffs) = 1000 * 50 / (90 + 10) = 500.
  const cv::Mat point = geometry.Q * cv::Mat(cv::Vec4d(320.0, 240.0, 90.0, 1.0));
  EXPECT_NEAR(point.at<double>(2) / point.at<double>(3), 500.0, 1e-9);
  EXPECT_THROW(rectified_geometry(0.0, 0.0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(rectified_geometry(1.0, 0.0, 0.0, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
