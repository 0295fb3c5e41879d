// The SCARED adapter end to end on a miniature raw release: an unrectified keyframe pair, its XYZ
// point map and a stacked rgb.mp4 are rendered from a known rectified scene (a textured plane) and
// a distorted, rotated calibration; the adapter must give back rectified frames whose ground truth
// is the scene's disparity and explains the right image.
#include "stages/datasets/scared.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "stages/geometry/calibration.h"
#include "stages/geometry/rectification.h"
#include "stages/io/float_tiff.h"
#include "tests/stages/datasets/dataset_test_util.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

using testing::write_image;

const cv::Size kSize(96, 64);    // one view
constexpr double kDepth = 40.0;  // mm, the plane Z = kDepth in the rectified left camera
constexpr int kVideoFrames = 5;

StereoCalibration make_calibration() {
  StereoCalibration calibration;
  calibration.K1 = (cv::Mat_<double>(3, 3) << 80, 0, 47, 0, 80, 33, 0, 0, 1);
  calibration.K2 = (cv::Mat_<double>(3, 3) << 81, 0, 49, 0, 81, 31, 0, 0, 1);
  calibration.D1 = (cv::Mat_<double>(1, 5) << -0.03, 0.01, 0, 0, 0);
  calibration.D2 = (cv::Mat_<double>(1, 5) << -0.02, 0.0, 0, 0, 0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), calibration.R);
  calibration.T = (cv::Mat_<double>(3, 1) << -4.0, 0.05, 0.02);
  return calibration;
}

void write_scared_yaml(const std::string& path, const StereoCalibration& c) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  cv::FileStorage file(path, cv::FileStorage::WRITE);
  file << "M1" << c.K1 << "D1" << c.D1 << "M2" << c.K2 << "D2" << c.D2 << "R" << c.R << "T" << c.T;
}

// A smooth procedural texture of the rectified left image, defined at any real (u, v).
cv::Vec3b texture(double u, double v) {
  cv::Vec3b colour;
  for (int c = 0; c < 3; ++c) {
    const double value = 128 + 45 * std::sin(0.31 * u + 0.12 * v + c) +
                         35 * std::sin(0.21 * v - 0.17 * u + 2 * c) +
                         25 * std::sin(0.43 * u + 0.37 * v + 1.3 * c);
    colour[c] = cv::saturate_cast<uchar>(value);
  }
  return colour;
}

// The rectified pixel coordinates of every unrectified pixel of one camera.
cv::Mat rectified_coordinates(const cv::Mat& K, const cv::Mat& D, const cv::Mat& R,
                              const cv::Mat& P) {
  std::vector<cv::Point2f> pixels;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) pixels.emplace_back(x, y);
  }
  std::vector<cv::Point2f> rectified;
  cv::undistortPoints(pixels, rectified, K, D, R, P);
  return cv::Mat(rectified, true).reshape(2, kSize.height);
}

struct Scene {
  cv::Mat left, right;  // unrectified views, BGR
  cv::Mat xyz;          // per unrectified left pixel: the plane point in that camera, mm
  double disparity = 0.0;
};

Scene render(const StereoCalibration& calibration, const Rectifier& rectifier) {
  Scene scene;
  const double f = rectifier.P1().at<double>(0, 0);
  scene.disparity = -rectifier.P2().at<double>(0, 3) / kDepth;  // f * B / Z
  const cv::Mat left_at =
      rectified_coordinates(calibration.K1, calibration.D1, rectifier.R1(), rectifier.P1());
  const cv::Mat right_at =
      rectified_coordinates(calibration.K2, calibration.D2, rectifier.R2(), rectifier.P2());
  const cv::Matx33d r1_t = cv::Matx33d(rectifier.R1()).t();
  const double cx = rectifier.P1().at<double>(0, 2), cy = rectifier.P1().at<double>(1, 2);
  scene.left.create(kSize, CV_8UC3);
  scene.right.create(kSize, CV_8UC3);
  scene.xyz.create(kSize, CV_32FC3);
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const cv::Point2f l = left_at.at<cv::Point2f>(y, x);
      const cv::Point2f r = right_at.at<cv::Point2f>(y, x);
      scene.left.at<cv::Vec3b>(y, x) = texture(l.x, l.y);
      scene.right.at<cv::Vec3b>(y, x) = texture(r.x + scene.disparity, r.y);
      const cv::Vec3d q(kDepth * (l.x - cx) / f, kDepth * (l.y - cy) / f, kDepth);
      const cv::Vec3d p = r1_t * q;
      scene.xyz.at<cv::Vec3f>(y, x) = cv::Vec3f(p[0], p[1], p[2]);
    }
  }
  return scene;
}

// SCARED stores X, Y, Z; write_float_tiff reverses channels, so hand it Z, Y, X.
void write_point_map(const std::string& path, const cv::Mat& xyz) {
  cv::Mat zyx;
  cv::cvtColor(xyz, zyx, cv::COLOR_BGR2RGB);
  write_float_tiff(path, zyx);
}

void write_video(const std::string& path, const Scene& scene) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 25.0,
                         cv::Size(kSize.width, 2 * kSize.height));
  ASSERT_TRUE(writer.isOpened()) << "cannot write " << path;
  cv::Mat stacked;
  cv::vconcat(scene.left, scene.right, stacked);
  for (int i = 0; i < kVideoFrames; ++i) writer.write(stacked);
}

// dataset_1/keyframe_1 (+ more keyframes when asked) under `root`.
Scene write_keyframe(const std::string& dir) {
  const StereoCalibration calibration = make_calibration();
  const Rectifier rectifier(calibration, kSize);
  const Scene scene = render(calibration, rectifier);
  write_scared_yaml(dir + "/endoscope_calibration.yaml", calibration);
  write_image(dir + "/Left_Image.png", scene.left);
  write_image(dir + "/Right_Image.png", scene.right);
  write_point_map(dir + "/left_depth_map.tiff", scene.xyz);
  write_video(dir + "/data/rgb.mp4", scene);
  return scene;
}

double mean_abs_difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  const cv::Scalar mean = cv::mean(difference);
  return (mean[0] + mean[1] + mean[2]) / 3.0;
}

TEST(Scared, KeyframeIsRectifiedWithGroundTruthFromThePointMap) {
  const std::string root = tistsl::testing::scratch_dir("scared_release");
  const Scene scene = write_keyframe(root + "/dataset_1/keyframe_1");
  EXPECT_TRUE(looks_like_scared(root));
  Dataset dataset = open_scared(root);
  EXPECT_EQ(dataset.kind, "scared");
  ASSERT_EQ(dataset.sequences.size(), 2u);
  StereoSequence& keyframe = *dataset.sequences[0].sequence;
  EXPECT_EQ(keyframe.name(), "dataset_1/keyframe_1");
  ASSERT_EQ(keyframe.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].labelled, std::vector<std::size_t>{0});
  const StereoFrame frame = keyframe.read(0);
  EXPECT_EQ(frame.name, "dataset_1_keyframe_1");
  ASSERT_EQ(frame.disparity.size(), kSize);
  int known = 0;
  double worst = 0.0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const float d = frame.disparity.at<float>(y, x);
      if (d <= 0.0f) continue;
      ++known;
      worst = std::max(worst, std::abs(d - scene.disparity));
    }
  }
  EXPECT_GT(known, kSize.area() / 2);
  EXPECT_LT(worst, 1e-3);
  const testing::WarpErrors errors = testing::warp_errors(frame);
  EXPECT_GT(errors.ratio(), 3.0) << errors.warped << " vs " << errors.zero;
  const testing::WarpErrors wrong_scale = testing::warp_errors(frame, 0.5f);
  EXPECT_LT(wrong_scale.ratio(), 3.0);
  ASSERT_TRUE(keyframe.geometry().has_value());
  EXPECT_NEAR(keyframe.geometry()->baseline, 4.0, 0.01);
}

TEST(Scared, VideoIsSplitTopBottomAndRectifiedLikeTheKeyframe) {
  const std::string root = tistsl::testing::scratch_dir("scared_video");
  write_keyframe(root + "/dataset_3/keyframe_2");
  ScaredOptions options;
  options.max_video_frames = 3;
  Dataset dataset = open_scared(root + "/dataset_3", options);
  ASSERT_EQ(dataset.sequences.size(), 2u);
  const StereoFrame keyframe = dataset.sequences[0].sequence->read(0);
  StereoSequence& video = *dataset.sequences[1].sequence;
  EXPECT_EQ(video.name(), "dataset_3/keyframe_2/video");
  EXPECT_EQ(video.size(), 3u);
  EXPECT_TRUE(dataset.sequences[1].labelled.empty());
  EXPECT_EQ(video.image_size(), kSize);
  ASSERT_TRUE(video.geometry().has_value());
  EXPECT_DOUBLE_EQ(video.geometry()->focal_px, dataset.sequences[0].sequence->geometry()->focal_px);
  const StereoFrame frame = video.read(2);
  EXPECT_EQ(frame.sequence, "dataset_3/keyframe_2/video");
  EXPECT_TRUE(frame.disparity.empty());
  // mp4v is lossy: the rectified video frame matches the rectified keyframe up to coding noise,
  // far closer than the other view (which a swapped split would give).
  const double same = mean_abs_difference(frame.left, keyframe.left);
  EXPECT_LT(same, 0.25 * mean_abs_difference(frame.left, keyframe.right)) << same;
  EXPECT_LT(mean_abs_difference(frame.right, keyframe.right),
            0.25 * mean_abs_difference(frame.right, keyframe.left));
  EXPECT_EQ(clips(dataset, 3, 1).size(), 1u);
}

TEST(Scared, SelectsSubjectsKeyframesAndVideo) {
  const std::string root = tistsl::testing::scratch_dir("scared_select");
  write_keyframe(root + "/dataset_1/keyframe_1");
  std::filesystem::create_directories(root + "/dataset_2");
  std::filesystem::copy(root + "/dataset_1/keyframe_1", root + "/dataset_2/keyframe_4",
                        std::filesystem::copy_options::recursive);
  EXPECT_EQ(open_scared(root).sequences.size(), 4u);
  ScaredOptions options;
  options.subjects = {2};
  options.video = false;
  Dataset dataset = open_scared(root, options);
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(dataset.sequences[0].sequence->name(), "dataset_2/keyframe_4");
  options.subjects = {};
  options.keyframes = {1};
  EXPECT_EQ(open_scared(root, options).sequences[0].sequence->name(), "dataset_1/keyframe_1");
  EXPECT_EQ(scared_paper_subjects(), (std::vector<int>{1, 2, 3, 6, 7}));
  options.keyframes = {};
  options.subjects = {6};
  try {
    open_scared(root, options);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("SCARED dataset '" + root + "': no keyframe left"),
              std::string::npos)
        << e.what();
  }
  // The keyframe folder itself as root keeps its dataset_N prefix.
  Dataset single = open_scared(root + "/dataset_2/keyframe_4");
  EXPECT_EQ(single.sequences[0].sequence->name(), "dataset_2/keyframe_4");
}

TEST(Scared, VideoGroundTruthFromScenePointsWhenAsked) {
  const std::string root = tistsl::testing::scratch_dir("scared_scene_points");
  const std::string dir = root + "/dataset_1/keyframe_1";
  const Scene scene = write_keyframe(dir);
  std::filesystem::create_directories(dir + "/data/scene_points");
  write_point_map(dir + "/data/scene_points/scene_points000001.tiff", scene.xyz);
  write_point_map(dir + "/data/scene_points/scene_points000099.tiff", scene.xyz);  // past the end
  EXPECT_TRUE(open_scared(root).sequences[1].labelled.empty());                    // off by default
  ScaredOptions options;
  options.video_ground_truth = true;
  Dataset dataset = open_scared(root, options);
  EXPECT_EQ(dataset.sequences[1].labelled, std::vector<std::size_t>{1});
  const StereoFrame frame = dataset.sequences[1].sequence->read(1);
  ASSERT_FALSE(frame.disparity.empty());
  cv::Mat known = frame.disparity > 0.0f;
  EXPECT_GT(cv::countNonZero(known), kSize.area() / 2);
  double low = 0.0, high = 0.0;
  cv::minMaxLoc(frame.disparity, nullptr, &high);
  cv::minMaxLoc(frame.disparity, &low, nullptr, nullptr, nullptr, known);
  EXPECT_NEAR(low, scene.disparity, 1e-3);
  EXPECT_NEAR(high, scene.disparity, 1e-3);
  EXPECT_TRUE(dataset.sequences[1].sequence->read(0).disparity.empty());
}

TEST(Scared, BadLayoutsThrowOneLineNamingTheRootOrFile) {
  const std::string empty = tistsl::testing::scratch_dir("scared_empty");
  try {
    open_scared(empty);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("SCARED dataset '" + empty + "': no keyframe folder"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(looks_like_scared(empty));
  const std::string dir = tistsl::testing::scratch_dir("scared_badcalib") + "/dataset_1/keyframe_1";
  write_keyframe(dir);
  testing::write_text(dir + "/endoscope_calibration.yaml", "%YAML:1.0\n---\nM1: 1\n");
  try {
    open_scared(dir);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/endoscope_calibration.yaml"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tistsl::stages
