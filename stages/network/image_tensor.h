// The one place that converts between OpenCV matrices and tensors.
//
// Conventions (ARCHITECTURE.md section 2): cv::Mat images are BGR uint8 at the edges (image files
// are decoded to them by read_bgr_image, stages/io/image_file.h); image tensors are [N,3,H,W]
// float32 RGB in 0..255; disparity tensors are [N,1,H,W] float32 and disparity matrices CV_32FC1.
// Every function returns data that owns its memory. All functions are stateless and thread-safe;
// a Padder is immutable after construction.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <opencv2/core.hpp>

namespace tistsl::stages {

// CV_8UC3 BGR matrix -> [1,3,H,W] float32 RGB tensor in 0..255 (contiguous, CPU).
// Throws std::invalid_argument for another type or an empty matrix.
torch::Tensor image_to_tensor(const cv::Mat& bgr_u8);

// [1,1,H,W] or [H,W] floating tensor on any device -> CV_32FC1 matrix (a copy on the CPU).
// Throws std::invalid_argument for another shape or a non-floating dtype.
cv::Mat disparity_to_mat(const torch::Tensor& disp);

// CV_32FC1 matrix -> [1,1,H,W] float32 tensor (a copy on the CPU).
// Throws std::invalid_argument for another type or an empty matrix.
torch::Tensor mat_to_disparity(const cv::Mat& f32);

// IGEV-Stereo's InputPadder in 'sintel' mode: pads [N,C,H,W] tensors by edge replication so that
// height and width become multiples of `divisor`, splitting each padding as evenly as possible
// (the extra pixel goes to the bottom / right), and crops results back with unpad.
// A 375x450 image with divisor 32 becomes 384x480: top 4, bottom 5, left 15, right 15.
class Padder {
 public:
  // Throws std::invalid_argument unless height, width (pixels) and divisor are >= 1.
  Padder(int64_t height, int64_t width, int64_t divisor = 32);

  // [N,C,H,W] -> [N,C,padded_height,padded_width]; throws std::invalid_argument when the input is
  // not 4-D or its H and W differ from the constructor's.
  torch::Tensor pad(const torch::Tensor& image) const;

  // [...,padded_height,padded_width] -> [...,H,W] (a view into the input); throws
  // std::invalid_argument when the input has fewer than 2 dimensions or other trailing sizes.
  torch::Tensor unpad(const torch::Tensor& padded) const;

  int64_t height() const { return height_; }
  int64_t width() const { return width_; }
  int64_t padded_height() const { return height_ + top_ + bottom_; }
  int64_t padded_width() const { return width_ + left_ + right_; }
  int64_t top() const { return top_; }
  int64_t bottom() const { return bottom_; }
  int64_t left() const { return left_; }
  int64_t right() const { return right_; }

 private:
  int64_t height_;
  int64_t width_;
  int64_t top_;
  int64_t bottom_;
  int64_t left_;
  int64_t right_;
};

}  // namespace tistsl::stages
