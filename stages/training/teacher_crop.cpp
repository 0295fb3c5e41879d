#include "stages/training/teacher_crop.h"

#include <stdexcept>

namespace tistsl::stages {

torch::Tensor crop_prediction(const torch::Tensor& disparity, const SpatialDraw& draw,
                              int64_t height, int64_t width) {
  if (disparity.dim() != 4 || disparity.size(1) != 1 || height < 1 || width < 1) {
    throw std::invalid_argument("crop_prediction: needs [N,1,H,W] disparity and a positive crop");
  }
  const double source_height = static_cast<double>(disparity.size(2));
  const double source_width = static_cast<double>(disparity.size(3));
  const auto options = disparity.options();
  // Crop pixel u samples source x = (u + x0 + 0.5) / scale_x - 0.5 (augmentation.cpp crop_map);
  // grid_sample without align_corners reads normalised (2 x + 1) / W - 1.
  const torch::Tensor u = torch::arange(width, options);
  const torch::Tensor v = torch::arange(height, options);
  const torch::Tensor x = (u + draw.x0 + 0.5) / draw.scale_x - 0.5;
  const torch::Tensor y = (v + draw.y0 + 0.5) / draw.scale_y - 0.5;
  const torch::Tensor gx =
      ((2 * x + 1) / source_width - 1).view({1, width}).expand({height, width});
  const torch::Tensor gy =
      ((2 * y + 1) / source_height - 1).view({height, 1}).expand({height, width});
  const torch::Tensor grid =
      torch::stack({gx, gy}, -1).unsqueeze(0).expand({disparity.size(0), height, width, 2});
  namespace F = torch::nn::functional;
  const torch::Tensor cropped = F::grid_sample(disparity, grid,
                                               F::GridSampleFuncOptions()
                                                   .mode(torch::kBilinear)
                                                   .padding_mode(torch::kBorder)
                                                   .align_corners(false));
  return cropped * draw.scale_x;
}

torch::Tensor visible_in_crop(const torch::Tensor& disparity) {
  if (disparity.dim() != 4 || disparity.size(1) != 1) {
    throw std::invalid_argument("visible_in_crop: needs [N,1,h,w] disparity");
  }
  const torch::Tensor u = torch::arange(disparity.size(3), disparity.options()).view({1, 1, 1, -1});
  return (u - disparity >= 0).to(disparity.scalar_type());
}

}  // namespace tistsl::stages
