// The dataset adapters on the real samples in ../shared/data (see its README.md). The format
// readers are checked on the same files in tests/stages/io/real_data_test.cpp; here the adapters
// must find the frames, pick the right scale and hand out ground truth that explains the pair.
// Measured ratios (zero-disparity error / warped error): SCARED 5.4, KITTI 4.7, cones 5.4,
// teddy 6.0, tsukuba 5.1, venus 6.2, Scene Flow 3.7; at half scale all fall below 3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "stages/datasets/kitti.h"
#include "stages/datasets/middlebury.h"
#include "stages/datasets/scared.h"
#include "stages/datasets/scene_flow.h"
#include "stages/io/float_tiff.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

#define REQUIRE_DATA(dir_var, shared, sub)           \
  const std::string dir_var = shared + "/data/" sub; \
  if (!fs::is_directory(dir_var)) GTEST_SKIP() << dir_var << " is absent: test skipped"

// Ground truth read with the right scale explains the pair at least 3x better than zero
// disparity; the same ground truth at half scale must not pass that bar.
void expect_explains_pair(const StereoFrame& frame, const std::string& what) {
  ASSERT_FALSE(frame.disparity.empty()) << what;
  const testing::WarpErrors errors = testing::warp_errors(frame);
  EXPECT_GT(errors.pixels, 1000) << what;
  EXPECT_GE(errors.ratio(), 3.0) << what << ": warped " << errors.warped << " vs zero "
                                 << errors.zero;
  EXPECT_LT(testing::warp_errors(frame, 0.5f).ratio(), 3.0) << what;
  std::cout << "[ ratio    ] " << what << ": " << errors.ratio() << "\n";
}

TEST(DatasetRealData, KittiAdapterReadsScene46WithTheRightScale) {
  TISTSL_REQUIRE_SHARED(shared);
  REQUIRE_DATA(root, shared, "kitti2015_000046");
  Dataset dataset = open_kitti(root);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "000046");
  ASSERT_EQ(labelled_frames(dataset).size(), 1u);
  const StereoFrame frame = read_frame(dataset, labelled_frames(dataset)[0]);
  EXPECT_EQ(frame.name, "000046_10");
  EXPECT_EQ(frame.left.size(), cv::Size(1242, 375));
  expect_explains_pair(frame, "KITTI 000046_10");
}

TEST(DatasetRealData, MiddleburyAdapterReadsEach2003SceneWithItsScale) {
  TISTSL_REQUIRE_SHARED(shared);
  REQUIRE_DATA(root, shared, "middlebury_2003");
  Dataset dataset = open_middlebury(root);
  ASSERT_EQ(dataset.sequences.size(), 4u);
  ASSERT_EQ(labelled_frames(dataset).size(), 4u);
  for (DatasetSequence& entry : dataset.sequences) {
    expect_explains_pair(entry.sequence->read(0), "Middlebury " + entry.sequence->name());
  }
}

// The raw bytes parsed by hand: three '\n'-terminated header lines, then little-endian float32
// rows from the bottom of the image to the top.
cv::Mat parse_pfm_by_hand(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  std::size_t offset = 0;
  std::string lines[3];
  for (std::string& line : lines) {
    const std::size_t end = std::find(bytes.begin() + offset, bytes.end(), '\n') - bytes.begin();
    line.assign(bytes.data() + offset, end - offset);
    offset = end + 1;
  }
  EXPECT_EQ(lines[0], "Pf ");
  int width = 0, height = 0;
  std::istringstream(lines[1]) >> width >> height;
  EXPECT_LT(std::stod(lines[2]), 0.0);  // little-endian
  EXPECT_EQ(bytes.size(), offset + 4u * width * height);
  cv::Mat image(height, width, CV_32FC1);
  for (int row = 0; row < height; ++row) {
    std::memcpy(image.ptr<float>(height - 1 - row), bytes.data() + offset + 4u * row * width,
                4u * width);
  }
  return image;
}

TEST(DatasetRealData, SceneFlowAdapterReadsThePfmExactly) {
  TISTSL_REQUIRE_SHARED(shared);
  REQUIRE_DATA(root, shared, "sceneflow_A-0032-0006");
  Dataset dataset = open_scene_flow(root);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  StereoSequence& sequence = *dataset.sequences[0].sequence;
  EXPECT_EQ(sequence.name(), "A-0032-0006");
  EXPECT_EQ(sequence.image_size(), cv::Size(960, 540));
  const StereoFrame frame = sequence.read(0);
  const cv::Mat expected = parse_pfm_by_hand(root + "/disparity/left/A-0032-0006.pfm");
  ASSERT_EQ(frame.disparity.size(), expected.size());
  int64_t differing = 0, unknown = 0;
  for (int y = 0; y < expected.rows; ++y) {
    for (int x = 0; x < expected.cols; ++x) {
      const float value = expected.at<float>(y, x);
      const bool known = std::isfinite(value) && value > 0.0f;
      unknown += known ? 0 : 1;
      // Bit-exact for known values; the adapter turns anything else into 0.
      const float want = known ? value : 0.0f;
      if (std::memcmp(&want, &frame.disparity.at<float>(y, x), 4) != 0) ++differing;
    }
  }
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(unknown, 0);  // the sample has positive disparity everywhere
  expect_explains_pair(frame, "Scene Flow A-0032-0006");
}

// The 590x512 SCARED frame is already rectified; as a raw-release keyframe it gets an identity
// calibration (f = 1035.03 / 2 px, baseline 4.143 mm as in dataset 1, R = I, no distortion) and
// its disparity becomes the XYZ point map SCARED would ship.
void write_raw_keyframe(const std::string& sample, const std::string& dir) {
  const cv::Mat disparity = read_float_tiff(sample + "/disparity.tiff");
  const double f = 1035.03 / 2.0, baseline = 4.143;
  const double cx = (disparity.cols - 1) / 2.0, cy = (disparity.rows - 1) / 2.0;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << f, 0, cx, 0, f, cy, 0, 0, 1);
  fs::create_directories(dir);
  cv::FileStorage yaml(dir + "/endoscope_calibration.yaml", cv::FileStorage::WRITE);
  yaml << "M1" << K << "D1" << cv::Mat::zeros(1, 5, CV_64F) << "M2" << K << "D2"
       << cv::Mat::zeros(1, 5, CV_64F) << "R" << cv::Mat::eye(3, 3, CV_64F) << "T"
       << (cv::Mat_<double>(3, 1) << -baseline, 0, 0);
  yaml.release();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat zyx(disparity.size(), CV_32FC3, cv::Scalar::all(nan));  // write_float_tiff reverses
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      if (!(d > 0.0f)) continue;
      const double z = f * baseline / d;
      zyx.at<cv::Vec3f>(y, x) = cv::Vec3f(z, (y - cy) * z / f, (x - cx) * z / f);
    }
  }
  write_float_tiff(dir + "/left_depth_map.tiff", zyx);
  fs::create_symlink(fs::absolute(sample + "/left.png"), dir + "/Left_Image.png");
  fs::create_symlink(fs::absolute(sample + "/right.png"), dir + "/Right_Image.png");
}

TEST(DatasetRealData, ScaredAdapterTurnsTheKeyframePointMapIntoDisparity) {
  TISTSL_REQUIRE_SHARED(shared);
  REQUIRE_DATA(sample, shared, "scared_d1_k2_590x512");
  const std::string root = tistsl::testing::scratch_dir("scared_real");
  write_raw_keyframe(sample, root + "/dataset_1/keyframe_2");
  Dataset dataset = open_scared(root);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "dataset_1/keyframe_2");
  const StereoFrame frame = dataset.sequences[0].sequence->read(0);
  ASSERT_EQ(frame.disparity.size(), cv::Size(590, 512));
  // With identical cameras rectification is the identity, so the point map gives back the
  // published disparity.
  const cv::Mat published = read_float_tiff(sample + "/disparity.tiff");
  int64_t known = 0, matched = 0;
  for (int y = 0; y < published.rows; ++y) {
    for (int x = 0; x < published.cols; ++x) {
      if (!(published.at<float>(y, x) > 0.0f)) continue;
      ++known;
      if (std::abs(frame.disparity.at<float>(y, x) - published.at<float>(y, x)) < 0.01f) ++matched;
    }
  }
  EXPECT_GT(matched, 0.99 * known) << matched << " of " << known;
  expect_explains_pair(frame, "SCARED dataset_1/keyframe_2");
}

}  // namespace
}  // namespace tistsl::stages
