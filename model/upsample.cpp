#include "model/upsample.h"

namespace tistsl::model {

namespace F = torch::nn::functional;

torch::Tensor context_upsample(const torch::Tensor& disp, const torch::Tensor& weights) {
  const int64_t b = disp.size(0), h = disp.size(2), w = disp.size(3);
  // [B,1,h,w] -> [B,9,h*w] -> [B,9,h,w], channel = ky*3 + kx
  const torch::Tensor unfolded =
      F::unfold(disp, F::UnfoldFuncOptions({3, 3}).padding(1)).reshape({b, 9, h, w});
  const torch::Tensor nearest = F::interpolate(
      unfolded,
      F::InterpolateFuncOptions().size(std::vector<int64_t>{4 * h, 4 * w}).mode(torch::kNearest));
  return (nearest * weights).sum(1, /*keepdim=*/true);
}

}  // namespace tistsl::model
