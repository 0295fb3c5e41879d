#include "stages/network/image_tensor.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace tistsl::stages {
namespace {

TEST(ImageTensor, BgrMatBecomesRgbTensor) {
  const cv::Mat blue(2, 3, CV_8UC3, cv::Scalar(255, 0, 0));
  const torch::Tensor tensor = image_to_tensor(blue);
  EXPECT_EQ(tensor.sizes(), (torch::IntArrayRef{1, 3, 2, 3}));
  EXPECT_EQ(tensor.dtype(), torch::kFloat32);
  EXPECT_TRUE(tensor.is_contiguous());
  EXPECT_EQ(tensor[0][2].min().item<float>(), 255.0f);
  EXPECT_EQ(tensor[0][0].max().item<float>(), 0.0f);
  EXPECT_EQ(tensor[0][1].max().item<float>(), 0.0f);
}

TEST(ImageTensor, TensorKeepsPixelPositionsAndOwnsMemory) {
  cv::Mat image(2, 3, CV_8UC3, cv::Scalar(0, 0, 0));
  image.at<cv::Vec3b>(1, 2) = cv::Vec3b(7, 8, 9);
  const torch::Tensor tensor = image_to_tensor(image);
  image.setTo(cv::Scalar(1, 1, 1));
  EXPECT_EQ(tensor[0][0][1][2].item<float>(), 9.0f);
  EXPECT_EQ(tensor[0][1][1][2].item<float>(), 8.0f);
  EXPECT_EQ(tensor[0][2][1][2].item<float>(), 7.0f);
  EXPECT_EQ(tensor.sum().item<float>(), 24.0f);
}

TEST(ImageTensor, ImageToTensorRejectsOtherTypes) {
  EXPECT_THROW(image_to_tensor(cv::Mat(2, 2, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(image_to_tensor(cv::Mat(2, 2, CV_32FC3)), std::invalid_argument);
  EXPECT_THROW(image_to_tensor(cv::Mat()), std::invalid_argument);
}

TEST(ImageTensor, DisparityRoundTripsThroughMat) {
  const torch::Tensor disp = torch::rand({1, 1, 4, 5}) * 100;
  const cv::Mat mat = disparity_to_mat(disp);
  ASSERT_EQ(mat.type(), CV_32FC1);
  EXPECT_EQ(mat.rows, 4);
  EXPECT_EQ(mat.cols, 5);
  EXPECT_EQ(mat.at<float>(3, 1), disp[0][0][3][1].item<float>());
  EXPECT_TRUE(torch::equal(mat_to_disparity(mat), disp));
  EXPECT_EQ(disparity_to_mat(disp[0][0]).at<float>(2, 4), disp[0][0][2][4].item<float>());
}

TEST(ImageTensor, DisparityFromNonContiguousInputs) {
  const torch::Tensor wide = torch::rand({1, 1, 4, 8});
  const torch::Tensor strided = wide.slice(3, 1, 8, 2);
  EXPECT_TRUE(torch::equal(mat_to_disparity(disparity_to_mat(strided)), strided));
  const cv::Mat big = disparity_to_mat(torch::rand({6, 6}));
  const cv::Mat roi = big(cv::Rect(1, 1, 3, 2));
  const torch::Tensor from_roi = mat_to_disparity(roi);
  EXPECT_EQ(from_roi.sizes(), (torch::IntArrayRef{1, 1, 2, 3}));
  EXPECT_EQ(from_roi[0][0][1][2].item<float>(), big.at<float>(2, 3));
}

TEST(ImageTensor, DisparityConversionsRejectBadShapes) {
  EXPECT_THROW(disparity_to_mat(torch::zeros({1, 2, 3, 3})), std::invalid_argument);
  EXPECT_THROW(disparity_to_mat(torch::zeros({3, 3, 3})), std::invalid_argument);
  EXPECT_THROW(disparity_to_mat(torch::zeros({3, 3}, torch::kInt64)), std::invalid_argument);
  EXPECT_THROW(mat_to_disparity(cv::Mat(2, 2, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(mat_to_disparity(cv::Mat()), std::invalid_argument);
}

TEST(Padder, AmountsFollowInputPadder) {
  const Padder padder(375, 450);
  EXPECT_EQ(padder.padded_height(), 384);
  EXPECT_EQ(padder.padded_width(), 480);
  EXPECT_EQ(padder.top(), 4);
  EXPECT_EQ(padder.bottom(), 5);
  EXPECT_EQ(padder.left(), 15);
  EXPECT_EQ(padder.right(), 15);
  const Padder exact(64, 128);
  EXPECT_EQ(exact.padded_height(), 64);
  EXPECT_EQ(exact.top() + exact.bottom() + exact.left() + exact.right(), 0);
  const Padder odd(33, 1, 32);
  EXPECT_EQ(odd.top(), 15);
  EXPECT_EQ(odd.bottom(), 16);
  EXPECT_EQ(odd.left(), 15);
  EXPECT_EQ(odd.right(), 16);
}

TEST(Padder, ReplicatesBorderValues) {
  const torch::Tensor image = torch::arange(2 * 3 * 5, torch::kFloat32).view({1, 2, 3, 5});
  const Padder padder(3, 5, 4);
  const torch::Tensor padded = padder.pad(image);
  ASSERT_EQ(padded.sizes(), (torch::IntArrayRef{1, 2, 4, 8}));
  ASSERT_EQ(padder.top(), 0);
  ASSERT_EQ(padder.bottom(), 1);
  ASSERT_EQ(padder.left(), 1);
  ASSERT_EQ(padder.right(), 2);
  EXPECT_EQ(padded[0][1][0][0].item<float>(), image[0][1][0][0].item<float>());
  EXPECT_EQ(padded[0][1][3][7].item<float>(), image[0][1][2][4].item<float>());
  EXPECT_TRUE(torch::equal(padded[0][0][3].slice(0, 1, 6), image[0][0][2]));
  EXPECT_TRUE(torch::equal(padded[0][0].select(1, 7).slice(0, 0, 3), image[0][0].select(1, 4)));
}

TEST(Padder, UnpadInvertsPad) {
  const torch::Tensor image = torch::rand({2, 3, 375, 450});
  const Padder padder(375, 450);
  EXPECT_TRUE(torch::equal(padder.unpad(padder.pad(image)), image));
  const torch::Tensor disparity = torch::rand({1, 1, 384, 480});
  EXPECT_EQ(padder.unpad(disparity).sizes(), (torch::IntArrayRef{1, 1, 375, 450}));
}

TEST(Padder, RejectsBadArguments) {
  EXPECT_THROW(Padder(0, 10), std::invalid_argument);
  EXPECT_THROW(Padder(10, -1), std::invalid_argument);
  try {
    Padder(10, 10, 0);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("divisor must be >= 1"), std::string::npos);
  }
  const Padder padder(10, 10);
  EXPECT_THROW(padder.pad(torch::zeros({1, 3, 10, 11})), std::invalid_argument);
  EXPECT_THROW(padder.pad(torch::zeros({3, 10, 10})), std::invalid_argument);
  EXPECT_THROW(padder.unpad(torch::zeros({1, 1, 10, 10})), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
