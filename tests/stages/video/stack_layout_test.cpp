#include "stages/video/stack_layout.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "tests/stages/io/format_test_util.h"

namespace tistsl::stages {
namespace {

using tistsl::testing::expect_rejected;

TEST(StackLayout, ParsesStackLayouts) {
  EXPECT_EQ(parse_stack_layout("top-bottom"), StackLayout::kTopBottom);
  EXPECT_EQ(parse_stack_layout("side-by-side"), StackLayout::kSideBySide);
  EXPECT_EQ(parse_stack_layout("none"), StackLayout::kNone);
  EXPECT_THROW(parse_stack_layout("vertical"), std::invalid_argument);
}

TEST(StackLayout, SplitsBothLayoutsIntoCopies) {
  cv::Mat frame(4, 6, CV_8UC3, cv::Scalar(1, 1, 1));
  frame.rowRange(2, 4).setTo(cv::Scalar(2, 2, 2));
  cv::Mat left, right;
  split_stacked(frame, StackLayout::kTopBottom, left, right);
  EXPECT_EQ(left.size(), cv::Size(6, 2));
  EXPECT_EQ(left.at<cv::Vec3b>(1, 5), cv::Vec3b(1, 1, 1));
  EXPECT_EQ(right.at<cv::Vec3b>(0, 0), cv::Vec3b(2, 2, 2));
  frame.setTo(cv::Scalar(9, 9, 9));
  EXPECT_EQ(left.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 1, 1));  // deep copies
  split_stacked(frame, StackLayout::kSideBySide, left, right);
  EXPECT_EQ(left.size(), cv::Size(3, 4));
  EXPECT_EQ(right.size(), cv::Size(3, 4));
  EXPECT_THROW(split_stacked(frame, StackLayout::kNone, left, right), std::invalid_argument);
}

TEST(StackLayout, ViewSizeRejectsOddSizesAndNoLayout) {
  EXPECT_EQ(stacked_view_size(cv::Size(1280, 2048), StackLayout::kTopBottom, "v.mp4"),
            cv::Size(1280, 1024));
  EXPECT_EQ(stacked_view_size(cv::Size(2560, 1024), StackLayout::kSideBySide, "v.mp4"),
            cv::Size(1280, 1024));
  expect_rejected([] { stacked_view_size(cv::Size(64, 33), StackLayout::kTopBottom, "v.mp4"); },
                  "v.mp4", "even height, got 64x33");
  expect_rejected([] { stacked_view_size(cv::Size(65, 32), StackLayout::kSideBySide, "v.mp4"); },
                  "v.mp4", "even width, got 65x32");
  expect_rejected([] { stacked_view_size(cv::Size(64, 32), StackLayout::kNone, "v.mp4"); }, "v.mp4",
                  "pass --layout");
}

}  // namespace
}  // namespace tistsl::stages
