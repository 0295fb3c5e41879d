// The full-frame teacher: its whole-frame prediction is cut to the student's crop with the
// geometry that crop_disparity (OpenCV's warpAffine) gives ground truth.
#include "stages/training/teacher_crop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <vector>

#include "stages/network/image_tensor.h"
#include "stages/training/augmentation.h"
#include "stages/training/trainer.h"
#include "stages/training/training_rng.h"
#include "tests/stages/training/training_fixtures.h"

namespace tistsl::stages {
namespace {

// A dense, smooth, positive disparity map, so crop_disparity keeps every pixel valid.
cv::Mat smooth_disparity(int rows, int cols) {
  cv::Mat d(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      d.at<float>(y, x) = static_cast<float>(5.0 + 0.1 * x + 0.05 * y + 2.0 * std::sin(x / 9.0));
    }
  }
  return d;
}

StereoFrame textured_frame(int rows, int cols, int seed) {
  StereoFrame frame;
  frame.sequence = "test";
  frame.name = "f" + std::to_string(seed);
  cv::RNG rng(seed);
  frame.left = cv::Mat(rows, cols, CV_8UC3);
  rng.fill(frame.left, cv::RNG::UNIFORM, 0, 256);
  frame.right = cv::Mat(rows, cols, CV_8UC3);
  rng.fill(frame.right, cv::RNG::UNIFORM, 0, 256);
  return frame;
}

// The crop written out pixel by pixel: bilinear at the source point of each crop pixel, edges
// replicated, values times scale_x.
cv::Mat bilinear_crop(const cv::Mat& d, const SpatialDraw& draw, int rows, int cols) {
  cv::Mat out(rows, cols, CV_32FC1);
  const auto at = [&d](int y, int x) {
    return static_cast<double>(
        d.at<float>(std::clamp(y, 0, d.rows - 1), std::clamp(x, 0, d.cols - 1)));
  };
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < cols; ++u) {
      const double x = (u + draw.x0 + 0.5) / draw.scale_x - 0.5;
      const double y = (v + draw.y0 + 0.5) / draw.scale_y - 0.5;
      const int x0 = static_cast<int>(std::floor(x));
      const int y0 = static_cast<int>(std::floor(y));
      const double fx = x - x0;
      const double fy = y - y0;
      const double value = (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
                           fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
      out.at<float>(v, u) = static_cast<float>(value * draw.scale_x);
    }
  }
  return out;
}

double max_abs(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  double high = 0;
  cv::minMaxLoc(diff, nullptr, &high);
  return high;
}

TEST(TeacherCrop, CutsAPredictionAsCropDisparityCutsGroundTruth) {
  const cv::Mat whole = smooth_disparity(100, 140);
  AugmentOptions options;
  options.crop_height = 64;
  options.crop_width = 96;
  TrainingRng rng(3);
  bool scaled = false;
  for (int i = 0; i < 8; ++i) {
    const SpatialDraw draw = draw_spatial(rng, whole.size(), options);
    scaled = scaled || std::abs(draw.scale_x - draw.scale_y) > 1e-3;
    cv::Mat expected, valid;
    crop_disparity(whole, draw, options, expected, valid);
    ASSERT_EQ(cv::countNonZero(valid), 64 * 96);
    const cv::Mat got = disparity_to_mat(crop_prediction(mat_to_disparity(whole), draw, 64, 96));
    // warpAffine interpolates with 1/32-pixel weights; the map's slope is below 0.4 px per px.
    EXPECT_LT(max_abs(got, expected), 0.02) << "draw " << i;
  }
  EXPECT_TRUE(scaled);  // a stretched draw was among them
}

TEST(TeacherCrop, RejectsBadShapes) {
  const SpatialDraw draw;
  EXPECT_THROW(crop_prediction(torch::zeros({1, 2, 8, 8}), draw, 4, 4), std::invalid_argument);
  EXPECT_THROW(crop_prediction(torch::zeros({8, 8}), draw, 4, 4), std::invalid_argument);
  EXPECT_THROW(crop_prediction(torch::zeros({1, 1, 8, 8}), draw, 0, 4), std::invalid_argument);
}

TEST(TeacherCrop, VisibleWhereTheMatchLiesInsideTheCrop) {
  // Columns 0..4 of one row with disparities 0, 2, 2, 3.5, 4: matches at 0, -1, 0, -0.5, 0.
  const torch::Tensor d = torch::tensor({0.0, 2.0, 2.0, 3.5, 4.0}).view({1, 1, 1, 5});
  const torch::Tensor visible = visible_in_crop(d);
  EXPECT_TRUE(torch::equal(visible.flatten(), torch::tensor({1.0, 0.0, 1.0, 0.0, 1.0})));
  EXPECT_EQ(visible.scalar_type(), d.scalar_type());
  EXPECT_THROW(visible_in_crop(torch::zeros({1, 2, 3, 3})), std::invalid_argument);
}

// Two clips of videos of different sizes in one batch, one of them not a multiple of the
// network's stride: the teacher sees each whole frame, and its labels are the crops of them.
TEST(TeacherCrop, TheTrainerLabelsEachCropFromItsWholeFrame) {
  AugmentOptions options;
  options.crop_height = 64;
  options.crop_width = 96;
  options.full_frame_teacher = true;
  std::vector<TrainingClip> clips;
  const std::vector<cv::Size> sizes = {{128, 96}, {150, 90}};
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    std::vector<StereoFrame> frames;
    for (int t = 0; t < 2; ++t) {
      frames.push_back(textured_frame(sizes[b].height, sizes[b].width, 10 * b + t));
    }
    TrainingRng rng(7 + b);
    clips.push_back(augment_clip(frames, rng, options));
    ASSERT_TRUE(clips.back().full_frame_teacher);
    EXPECT_EQ(max_abs(clips.back().teacher_left[1].reshape(1), frames[1].left.reshape(1)), 0.0);
    EXPECT_EQ(clips.back().student_left[1].size(), cv::Size(96, 64));
  }
  const TrainingBatch batch = make_batch({}, clips, torch::kCPU);
  ASSERT_FALSE(batch.clips.teacher_left.defined());
  ASSERT_EQ(batch.clips.whole_left.size(), 2u);
  Trainer trainer(testing::tiny_options(TrainingStage::kI2V), testing::tiny_student());
  const std::vector<torch::Tensor> labels =
      trainer.teacher_predict(batch.clips, model::Mode::kImage);
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(labels[1].sizes(), torch::IntArrayRef({2, 1, 64, 96}));
  EXPECT_TRUE(torch::isfinite(labels[1]).all().item<bool>());
  // The first video is 96x128, a multiple of 32: its whole-frame prediction needs no padding.
  const std::vector<torch::Tensor> whole = trainer.teacher_predict(
      batch.clips.whole_left[0], batch.clips.whole_right[0], model::Mode::kImage);
  for (int t = 0; t < 2; ++t) {
    const cv::Mat expected = bilinear_crop(disparity_to_mat(whole[t]), clips[0].spatial, 64, 96);
    const cv::Mat got = disparity_to_mat(labels[t].slice(0, 0, 1));
    EXPECT_LT(max_abs(got, expected), 1e-3) << "frame " << t;
  }
}

}  // namespace
}  // namespace tistsl::stages
