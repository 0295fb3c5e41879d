#include "stages/network/image_tensor.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

torch::Tensor image_to_tensor(const cv::Mat& bgr_u8) {
  if (bgr_u8.empty() || bgr_u8.type() != CV_8UC3) {
    throw std::invalid_argument("image_to_tensor: image must be a non-empty CV_8UC3 BGR matrix");
  }
  cv::Mat rgb;
  cv::cvtColor(bgr_u8, rgb, cv::COLOR_BGR2RGB);
  // [H,W,3] uint8 borrowed from `rgb` -> [1,3,H,W] float32 owning its memory.
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8)
      .to(torch::kFloat32)
      .permute({2, 0, 1})
      .contiguous()
      .unsqueeze(0);
}

cv::Mat disparity_to_mat(const torch::Tensor& disp) {
  const bool shape_ok =
      disp.dim() == 2 || (disp.dim() == 4 && disp.size(0) == 1 && disp.size(1) == 1);
  if (!shape_ok || disp.numel() == 0 || !disp.is_floating_point()) {
    throw std::invalid_argument(
        "disparity_to_mat: disparity must be a non-empty floating [1,1,H,W] or [H,W] tensor, "
        "got " +
        std::string(c10::str(disp.sizes())));
  }
  const torch::Tensor cpu = disp.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int rows = static_cast<int>(disp.size(-2));
  const int cols = static_cast<int>(disp.size(-1));
  return cv::Mat(rows, cols, CV_32FC1, cpu.data_ptr<float>()).clone();
}

torch::Tensor mat_to_disparity(const cv::Mat& f32) {
  if (f32.empty() || f32.type() != CV_32FC1) {
    throw std::invalid_argument("mat_to_disparity: disparity must be a non-empty CV_32FC1 matrix");
  }
  const cv::Mat continuous = f32.isContinuous() ? f32 : f32.clone();
  return torch::from_blob(continuous.data, {1, 1, f32.rows, f32.cols}, torch::kFloat32).clone();
}

Padder::Padder(int64_t height, int64_t width, int64_t divisor) : height_(height), width_(width) {
  if (height < 1 || width < 1) {
    throw std::invalid_argument("Padder: height and width must be >= 1, got " +
                                std::to_string(height) + "x" + std::to_string(width));
  }
  if (divisor < 1) {
    throw std::invalid_argument("Padder: divisor must be >= 1, got " + std::to_string(divisor));
  }
  // Same arithmetic as the official InputPadder, so padded inputs match the Python pipeline.
  const int64_t pad_ht = (((height / divisor) + 1) * divisor - height) % divisor;
  const int64_t pad_wd = (((width / divisor) + 1) * divisor - width) % divisor;
  top_ = pad_ht / 2;
  bottom_ = pad_ht - top_;
  left_ = pad_wd / 2;
  right_ = pad_wd - left_;
}

torch::Tensor Padder::pad(const torch::Tensor& image) const {
  if (image.dim() != 4 || image.size(2) != height_ || image.size(3) != width_) {
    throw std::invalid_argument("Padder::pad: input must be [N,C," + std::to_string(height_) + "," +
                                std::to_string(width_) + "], got " +
                                std::string(c10::str(image.sizes())));
  }
  namespace F = torch::nn::functional;
  return F::pad(image, F::PadFuncOptions({left_, right_, top_, bottom_}).mode(torch::kReplicate));
}

torch::Tensor Padder::unpad(const torch::Tensor& padded) const {
  if (padded.dim() < 2 || padded.size(-2) != padded_height() || padded.size(-1) != padded_width()) {
    throw std::invalid_argument(
        "Padder::unpad: input must end in [" + std::to_string(padded_height()) + "," +
        std::to_string(padded_width()) + "], got " + std::string(c10::str(padded.sizes())));
  }
  return padded.slice(-2, top_, top_ + height_).slice(-1, left_, left_ + width_);
}

}  // namespace tistsl::stages
