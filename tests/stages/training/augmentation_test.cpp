#include "stages/training/augmentation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <vector>

namespace tistsl::stages {
namespace {

StereoFrame textured_frame(int rows, int cols, float disparity, int seed = 1) {
  StereoFrame frame;
  frame.sequence = "test";
  frame.name = "f";
  cv::RNG rng(seed);
  frame.left = cv::Mat(rows, cols, CV_8UC3);
  rng.fill(frame.left, cv::RNG::UNIFORM, 0, 256);
  frame.right = frame.left.clone();
  frame.disparity = cv::Mat(rows, cols, CV_32FC1, cv::Scalar(disparity));
  return frame;
}

AugmentOptions crop_options(int h, int w) {
  AugmentOptions options;
  options.crop_height = h;
  options.crop_width = w;
  return options;
}

double max_abs_difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  double high = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &high);
  return high;
}

TEST(Augmentation, PairHasCropSizeAndScaledDisparity) {
  const StereoFrame frame = textured_frame(120, 160, 10.0f);
  const AugmentOptions options = crop_options(64, 96);
  for (uint64_t seed = 0; seed < 5; ++seed) {
    TrainingRng rng(seed), replay(seed);
    const TrainingPair pair = augment_pair(frame, rng, options);
    draw_photometric(replay, frame.left.size(), options);
    const SpatialDraw spatial = draw_spatial(replay, frame.left.size(), options);
    ASSERT_EQ(pair.left.size(), cv::Size(96, 64));
    ASSERT_EQ(pair.right.size(), cv::Size(96, 64));
    ASSERT_EQ(pair.disparity.type(), CV_32FC1);
    EXPECT_EQ(cv::countNonZero(pair.valid), 64 * 96);  // dense ground truth stays dense
    double low = 0, high = 0;
    cv::minMaxLoc(pair.disparity, &low, &high);
    EXPECT_NEAR(low, 10.0 * spatial.scale_x, 1e-4);
    EXPECT_NEAR(high, 10.0 * spatial.scale_x, 1e-4);
  }
}

TEST(Augmentation, SpatialDrawFollowsIgevRanges) {
  const AugmentOptions options = crop_options(64, 96);
  TrainingRng rng(9);
  for (int i = 0; i < 200; ++i) {
    const SpatialDraw d = draw_spatial(rng, {300, 200}, options);
    // 2^-0.2 * 2^-0.2 (scale and stretch) .. 2^0.4 * 2^0.2, never below (crop + 8) / size.
    EXPECT_GE(d.scale_x, std::max(std::exp2(-0.4), 72.0 / 200) - 1e-12);
    EXPECT_LE(d.scale_x, std::exp2(0.6) + 1e-12);
    EXPECT_GE(d.right_dy, -2);
    EXPECT_LE(d.right_dy, 2);
    EXPECT_GE(d.x0, 2);
    EXPECT_LE(d.x0 + options.crop_width + 2, static_cast<int>(std::lround(300 * d.scale_x)));
  }
  // An image smaller than the crop is enlarged to the crop plus 8 px.
  const SpatialDraw small = draw_spatial(rng, {50, 40}, options);
  EXPECT_GE(small.scale_y * 40, 72 - 1e-9);
  EXPECT_GE(small.scale_x * 50, 104 - 1e-9);
}

TEST(Augmentation, YJitterShiftsTheRightCropByWholeRows) {
  cv::Mat rows(80, 100, CV_8UC3);
  for (int r = 0; r < rows.rows; ++r) rows.row(r).setTo(cv::Scalar::all(r));
  const AugmentOptions options = crop_options(32, 64);
  SpatialDraw draw;
  draw.x0 = 5;
  draw.y0 = 10;
  const cv::Mat left = crop_image(rows, draw, options);
  const cv::Mat right = crop_image(rows, draw, options, 2);
  EXPECT_EQ(left.at<cv::Vec3b>(0, 0)[0], 10);
  EXPECT_EQ(right.at<cv::Vec3b>(0, 0)[0], 12);
  EXPECT_EQ(right.at<cv::Vec3b>(31, 63)[0], 43);
}

TEST(Augmentation, UnknownGroundTruthStaysUnknownAfterResize) {
  StereoFrame frame = textured_frame(100, 140, 8.0f);
  frame.disparity(cv::Rect(0, 0, 70, 100)).setTo(0.0f);  // left half unknown
  SpatialDraw draw;
  draw.scale_x = 1.3;
  draw.scale_y = 1.1;
  draw.x0 = 20;
  draw.y0 = 5;
  cv::Mat disparity, valid;
  crop_disparity(frame.disparity, draw, crop_options(64, 128), disparity, valid);
  // Output column c samples source column (c + 20.5) / 1.3 - 0.5: unknown below 70.
  EXPECT_EQ(valid.at<float>(10, 60), 0.0f);  // source x = 61.4
  EXPECT_EQ(disparity.at<float>(10, 60), 0.0f);
  EXPECT_EQ(valid.at<float>(10, 100), 1.0f);  // source x = 92.2
  EXPECT_NEAR(disparity.at<float>(10, 100), 8.0f * 1.3f, 1e-4);
  EXPECT_EQ(valid.at<float>(10, 71), 0.0f);  // source x = 69.9 mixes column 69 in
}

TEST(Augmentation, NeutralColorJitterKeepsTheImage) {
  const StereoFrame frame = textured_frame(40, 50, 1.0f);
  EXPECT_EQ(max_abs_difference(apply_color_jitter(frame.left, {}), frame.left), 0.0);
}

TEST(Augmentation, ColorJitterOperations) {
  const cv::Mat grey(4, 4, CV_8UC3, cv::Scalar(100, 100, 100));
  ColorJitterDraw brighter;
  brighter.brightness = 1.5;
  EXPECT_EQ(apply_color_jitter(grey, brighter).at<cv::Vec3b>(0, 0), cv::Vec3b(150, 150, 150));
  const cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(0, 0, 200));  // pure red (BGR)
  ColorJitterDraw desaturate;
  desaturate.saturation = 0.0;
  const cv::Vec3b grey_red = apply_color_jitter(colour, desaturate).at<cv::Vec3b>(0, 0);
  EXPECT_EQ(grey_red, cv::Vec3b(60, 60, 60));  // 0.299 * 200
  ColorJitterDraw half_turn;
  half_turn.hue = 0.5;
  EXPECT_EQ(apply_color_jitter(colour, half_turn).at<cv::Vec3b>(0, 0), cv::Vec3b(200, 200, 0));
  ColorJitterDraw flat;
  flat.contrast = 0.0;  // every pixel becomes the mean luminance
  cv::Mat halves(2, 2, CV_8UC3, cv::Scalar::all(0));
  halves.row(1).setTo(cv::Scalar::all(200));
  EXPECT_EQ(apply_color_jitter(halves, flat).at<cv::Vec3b>(0, 0), cv::Vec3b(100, 100, 100));
}

TEST(Augmentation, EraserFillsRightRectanglesWithTheRightMean) {
  cv::Mat left(60, 60, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat right(60, 60, CV_8UC3, cv::Scalar(50, 60, 70));
  right(cv::Rect(0, 0, 30, 60)).setTo(cv::Scalar(150, 160, 170));
  const cv::Mat left_before = left.clone();
  PhotometricDraw draw;
  draw.erased = {cv::Rect(40, 40, 10, 10)};
  apply_photometric(left, right, draw);
  EXPECT_EQ(max_abs_difference(left, left_before), 0.0);
  EXPECT_EQ(right.at<cv::Vec3b>(45, 45), cv::Vec3b(100, 110, 120));
  EXPECT_EQ(right.at<cv::Vec3b>(5, 45), cv::Vec3b(50, 60, 70));
}

TEST(Augmentation, ClipSharesOneCropAndTheTeacherSeesItClean) {
  std::vector<StereoFrame> frames;
  for (int t = 0; t < 3; ++t) frames.push_back(textured_frame(90, 120, 5.0f, 10 + t));
  AugmentOptions options = crop_options(64, 96);
  options.brightness = 0.9;  // make the photometric change certain to show
  options.eraser_probability = 1.0;
  TrainingRng rng(5), replay(5);
  const TrainingClip clip = augment_clip(frames, rng, options);
  draw_photometric(replay, frames[0].left.size(), options);
  const SpatialDraw spatial = draw_spatial(replay, frames[0].left.size(), options);
  ASSERT_EQ(clip.teacher_left.size(), 3u);
  for (int t = 0; t < 3; ++t) {
    EXPECT_EQ(
        max_abs_difference(clip.teacher_left[t], crop_image(frames[t].left, spatial, options)),
        0.0);
    EXPECT_EQ(max_abs_difference(clip.teacher_right[t],
                                 crop_image(frames[t].right, spatial, options, spatial.right_dy)),
              0.0);
    EXPECT_GT(max_abs_difference(clip.student_left[t], clip.teacher_left[t]), 0.0);
    EXPECT_EQ(clip.student_left[t].size(), clip.teacher_left[t].size());
  }
}

// With photometric_per_frame every student frame replays its own draw after the shared spatial
// one; without it, one draw serves the clip (the same frame content gives the same student view).
TEST(Augmentation, PerFramePhotometricDrawsDifferPerFrameAndKeepTheCrop) {
  const StereoFrame frame = textured_frame(90, 120, 5.0f, 3);
  const std::vector<StereoFrame> frames(3, frame);
  AugmentOptions options = crop_options(64, 96);
  options.eraser_probability = 1.0;
  TrainingRng per_clip_rng(8);
  const TrainingClip per_clip = augment_clip(frames, per_clip_rng, options);
  EXPECT_EQ(max_abs_difference(per_clip.student_right[0], per_clip.student_right[2]), 0.0);
  options.photometric_per_frame = true;
  TrainingRng rng(8), replay(8);
  const TrainingClip clip = augment_clip(frames, rng, options);
  const cv::Size size = frame.left.size();
  std::vector<PhotometricDraw> draws{draw_photometric(replay, size, options)};
  const SpatialDraw spatial = draw_spatial(replay, size, options);
  draws.push_back(draw_photometric(replay, size, options));
  draws.push_back(draw_photometric(replay, size, options));
  for (int t = 0; t < 3; ++t) {
    cv::Mat left = frame.left.clone(), right = frame.right.clone();
    apply_photometric(left, right, draws[t]);
    EXPECT_EQ(max_abs_difference(clip.student_right[t],
                                 crop_image(right, spatial, options, spatial.right_dy)),
              0.0)
        << "frame " << t;
    EXPECT_EQ(max_abs_difference(clip.teacher_left[t], per_clip.teacher_left[t]), 0.0)
        << "the crop and the teacher's view do not depend on the photometric draws";
  }
  EXPECT_GT(max_abs_difference(clip.student_right[0], clip.student_right[1]), 0.0);
  EXPECT_GT(max_abs_difference(clip.student_right[1], clip.student_right[2]), 0.0);
}

TEST(Augmentation, RejectsBadInputs) {
  StereoFrame unlabelled = textured_frame(90, 120, 1.0f);
  unlabelled.disparity.release();
  TrainingRng rng;
  EXPECT_THROW(augment_pair(unlabelled, rng, crop_options(64, 96)), std::invalid_argument);
  EXPECT_THROW(augment_clip({}, rng, crop_options(64, 96)), std::invalid_argument);
  std::vector<StereoFrame> mixed{textured_frame(90, 120, 1), textured_frame(91, 120, 1)};
  EXPECT_THROW(augment_clip(mixed, rng, crop_options(64, 96)), std::invalid_argument);
  EXPECT_THROW(validate(crop_options(60, 96)), std::invalid_argument);
  AugmentOptions bad = crop_options(64, 96);
  bad.eraser_probability = 1.5;
  EXPECT_THROW(validate(bad), std::invalid_argument);
  EXPECT_NO_THROW(validate(crop_options(64, 96)));
}

}  // namespace
}  // namespace tistsl::stages
