// The per-sequence report pictures collected frame by frame.
#include "stages/eval/sequence_pictures.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace tistsl::stages {
namespace {

cv::Mat disparity(float value) { return cv::Mat(12, 16, CV_32FC1, cv::Scalar(value)); }

TEST(SequencePictures, CollectsProfilesErrorMapsAndCurves) {
  SequencePictureOptions options;
  options.error_map_frames = 2;
  options.min_profile_steps = 40;
  SequencePictures pictures("seq", {"ours", "baseline"}, 4, options);
  SequenceEvaluator ours("seq", {}), baseline("seq", {});
  for (int t = 0; t < 4; ++t) {
    const cv::Mat left(12, 16, CV_8UC3, cv::Scalar(20 * t, 50, 90));
    const cv::Mat gt = disparity(10.0f + t);
    pictures.add_frame(left, {disparity(10.0f + t), disparity(12.0f)}, gt);
    ours.add(disparity(10.0f + t), gt);
    baseline.add(disparity(12.0f), gt);
  }
  const SequenceMetrics a = ours.result(), b = baseline.result();
  const ReportSection section = pictures.section({&a, &b});
  EXPECT_EQ(section.title, "Sequence seq");
  // left frame, left profile, ground truth, 2 method profiles, 2 x 2 error maps, TEPE, EPE.
  ASSERT_EQ(section.images.size(), 11u);
  const cv::Mat& left_profile = section.images[1].image;
  EXPECT_EQ(left_profile.size(), cv::Size(16, 40));  // 4 frames x 10 rows each, middle row
  EXPECT_EQ(left_profile.at<cv::Vec3b>(39, 0), cv::Vec3b(60, 50, 90));
  EXPECT_EQ(section.images[2].caption, "ground truth profile");
  EXPECT_EQ(section.images[3].image.type(), CV_8UC3);
  EXPECT_NE(section.images[5].caption.find("ours, frame 0"), std::string::npos);
  EXPECT_NE(section.images[8].caption.find("baseline, frame 3"), std::string::npos);
  EXPECT_EQ(section.images[9].caption, "TEPE per frame pair (t-1, t)");
}

TEST(SequencePictures, WorksWithoutLeftVideoOrGroundTruth) {
  SequencePictures pictures("seq", {"ours"}, 2);
  pictures.add_frame(cv::Mat(), {disparity(3)}, cv::Mat());
  pictures.add_frame(cv::Mat(), {disparity(4)}, cv::Mat());
  const ReportSection section = pictures.section();
  ASSERT_EQ(section.images.size(), 1u);  // the method's profile only
  EXPECT_EQ(section.images[0].image.size(), cv::Size(16, 120));
}

TEST(SequencePictures, RejectsBadFrames) {
  EXPECT_THROW(SequencePictures("seq", {}, 2), std::invalid_argument);
  SequencePictures pictures("seq", {"ours"}, 2);
  EXPECT_THROW(pictures.section(), std::logic_error);
  EXPECT_THROW(pictures.add_frame(cv::Mat(), {}, cv::Mat()), std::invalid_argument);
  EXPECT_THROW(pictures.add_frame(cv::Mat(), {disparity(1)}, cv::Mat(3, 3, CV_32FC1)),
               std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
