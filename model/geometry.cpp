#include "model/geometry.h"

#include <c10/core/impl/LocalDispatchKeySet.h>

#include <cmath>

#include "model/precision.h"

namespace tistsl::model {

namespace F = torch::nn::functional;

torch::Tensor sample_along_x(const torch::Tensor& img, const torch::Tensor& x) {
  const int64_t width = img.size(-1);
  const torch::Tensor xgrid = 2.0 * x / static_cast<double>(width - 1) - 1.0;
  const torch::Tensor grid = torch::cat({xgrid, torch::zeros_like(xgrid)}, -1);  // [N,1,K,2]
  return F::grid_sample(img, grid,
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)
                            .padding_mode(torch::kZeros)
                            .align_corners(true));
}

CombinedGeoEncodingVolume::CombinedGeoEncodingVolume(const torch::Tensor& match_left,
                                                     const torch::Tensor& match_right,
                                                     const torch::Tensor& gev, int64_t radius,
                                                     int64_t levels)
    : radius_(radius),
      batch_(match_left.size(0)),
      height_(match_left.size(2)),
      width_(match_left.size(3)) {
  // The volume and its lookups stay fp32 under any autocast, as in the official code: the
  // correlation sums 96 products and bf16 would round them to 3 significant digits.
  const c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::autocast_dispatch_keyset);
  const int64_t b = batch_, h = height_, w = width_;
  // All-pairs correlation, a plain dot product over channels (no 1/sqrt(C), unlike RAFT):
  // [B,C,H,W1] x [B,C,H,W2] -> [B,H,W1,W2] -> [B*H*W1,1,1,W2]
  torch::Tensor corr = torch::einsum("aijk,aijh->ajkh", {match_left, match_right})
                           .reshape({b * h * w, 1, 1, match_right.size(3)});
  // [B,8,D,H,W] -> [B,H,W,8,D] -> [B*H*W,8,1,D]
  torch::Tensor volume =
      gev.permute({0, 3, 4, 1, 2}).reshape({b * h * w, gev.size(1), 1, gev.size(2)});
  gev_pyramid_.push_back(volume);
  corr_pyramid_.push_back(corr);
  for (int64_t i = 1; i < levels; ++i) {
    volume = F::avg_pool2d(volume, F::AvgPool2dFuncOptions({1, 2}).stride({1, 2}));
    corr = F::avg_pool2d(corr, F::AvgPool2dFuncOptions({1, 2}).stride({1, 2}));
    gev_pyramid_.push_back(volume);
    corr_pyramid_.push_back(corr);
  }
  coords_ = torch::arange(w, match_left.options().dtype(at_least_float32(match_left.scalar_type())))
                .view({1, 1, w, 1})
                .expand({b, h, w, 1})
                .reshape({b * h * w, 1, 1, 1});
}

torch::Tensor CombinedGeoEncodingVolume::lookup(const torch::Tensor& disp) const {
  const c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::autocast_dispatch_keyset);
  const int64_t taps = 2 * radius_ + 1;
  const torch::Tensor dx =
      torch::linspace(-radius_, radius_, taps, disp.options()).view({1, 1, taps, 1});
  const torch::Tensor d = disp.reshape({batch_ * height_ * width_, 1, 1, 1});
  std::vector<torch::Tensor> pyramid;
  for (size_t i = 0; i < gev_pyramid_.size(); ++i) {
    const double scale = std::pow(2.0, static_cast<double>(i));
    // [B*H*W,8,1,taps] -> [B,H,W,8*taps]
    pyramid.push_back(
        sample_along_x(gev_pyramid_[i], dx + d / scale).view({batch_, height_, width_, -1}));
    const torch::Tensor right_x = coords_ / scale - d / scale + dx;
    pyramid.push_back(
        sample_along_x(corr_pyramid_[i], right_x).view({batch_, height_, width_, -1}));
  }
  // [B,H,W,162] -> [B,162,H,W]
  return torch::cat(pyramid, -1).permute({0, 3, 1, 2}).contiguous();
}

}  // namespace tistsl::model
