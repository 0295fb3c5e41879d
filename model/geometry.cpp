#include "model/geometry.h"

#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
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

// (even + odd) / 2, bit for bit the pool's sums and halvings, straight into a contiguous tensor:
// avg_pool2d takes an [N,C,1,W] input for channels-last (its H is 1), and the copy back to
// contiguous cost as much as the pool.
torch::Tensor pool_pairs(const torch::Tensor& x) {
  const int64_t half = x.size(3) / 2;
  const torch::Tensor pairs = x.narrow(3, 0, 2 * half).unflatten(3, {half, 2});
  return torch::add(pairs.select(4, 0), pairs.select(4, 1)).mul_(0.5);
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
                           .reshape({b * h * w, 1, 1, match_right.size(3)})
                           .contiguous();
  // [B,8,D,H,W] -> [B,H,W,8,D] -> [B*H*W,8,1,D]
  // contiguous: the reshape may stay a strided view, which every lookup would then gather from.
  torch::Tensor volume =
      gev.permute({0, 3, 4, 1, 2}).reshape({b * h * w, gev.size(1), 1, gev.size(2)}).contiguous();
  gev_pyramid_.push_back(volume);
  corr_pyramid_.push_back(corr);
  for (int64_t i = 1; i < levels; ++i) {
    volume = pool_pairs(volume);
    corr = pool_pairs(corr);
    gev_pyramid_.push_back(volume);
    corr_pyramid_.push_back(corr);
  }
  coords_ = torch::arange(w, match_left.options().dtype(at_least_float32(match_left.scalar_type())))
                .view({1, 1, w, 1})
                .expand({b, h, w, 1})
                .reshape({b * h * w, 1, 1, 1});
}

torch::Tensor CombinedGeoEncodingVolume::lookup(const torch::Tensor& disp) const {
  const bool needs_gradient = torch::GradMode::is_enabled() &&
                              (gev_pyramid_[0].requires_grad() || corr_pyramid_[0].requires_grad());
  return disp.is_cpu() && !needs_gradient ? lookup_cpu(disp) : lookup_sampled(disp);
}

torch::Tensor CombinedGeoEncodingVolume::lookup_sampled(const torch::Tensor& disp) const {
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
  // [B,H,W,162] -> [B,162,H,W], in channels-last strides (contiguous(format) where it matters)
  return torch::cat(pyramid, -1).permute({0, 3, 1, 2});
}

namespace {

// The taps x + k for k = -r..r of grid_sample's bilinear interpolation along a row (align_corners,
// zero padding), x in pixels, into out[0..2r]: the taps share x's fractional part, so the floor
// and the weights are computed once, and a window inside the row needs no bounds checks.
template <typename T>
void interpolate_taps(const T* row, int64_t width, T x, int64_t radius, T* out) {
  const int64_t taps = 2 * radius + 1;
  if (!std::isfinite(x)) {
    for (int64_t t = 0; t < taps; ++t) out[t] = T(0);
    return;
  }
  const T left = std::floor(x);
  const T right_weight = x - left, left_weight = T(1) - right_weight;
  const int64_t first = static_cast<int64_t>(left) - radius;
  if (first >= 0 && first + taps < width) {
    for (int64_t t = 0; t < taps; ++t) {
      out[t] = left_weight * row[first + t] + right_weight * row[first + t + 1];
    }
    return;
  }
  for (int64_t t = 0; t < taps; ++t) {
    const int64_t i = first + t;
    T value = 0;
    if (i >= 0 && i < width) value += left_weight * row[i];
    if (i + 1 >= 0 && i + 1 < width) value += right_weight * row[i + 1];
    out[t] = value;
  }
}

// Asks the cache for a pixel's GEV rows and correlation row at one level, a few pixels ahead of
// the one being read. The pixels are read in order, yet the hardware prefetcher left the lookup
// waiting on memory that the convolutions had evicted since the last iteration: 1.65 ms a lookup
// in the network against 0.72 alone, 74% of its samples on one load; 0.6-0.75 ms with this.
// Only the window around the pixel's disparity, 2 cache lines a row of 3, ran as slowly as none.
template <typename T>
void prefetch_rows(const T* values, int64_t count) {
  constexpr int64_t kLine = 64 / static_cast<int64_t>(sizeof(T));  // values per cache line
  for (int64_t k = 0; k < count; k += kLine) __builtin_prefetch(values + k);
  __builtin_prefetch(values + count - 1);
}

}  // namespace

// The same taps as lookup_sampled, written straight into the [B,H,W,162] result, one pixel at a
// time: no sampling grids, no intermediate tensors, no concatenation.
torch::Tensor CombinedGeoEncodingVolume::lookup_cpu(const torch::Tensor& disp) const {
  RECORD_FUNCTION("tistsl::geo_lookup", std::vector<c10::IValue>({disp}));
  const int64_t pixels = batch_ * height_ * width_;
  const int64_t taps = 2 * radius_ + 1;
  const int64_t groups = gev_pyramid_[0].size(1);
  const auto levels = static_cast<int64_t>(gev_pyramid_.size());
  const int64_t per_level = (groups + 1) * taps;
  const torch::Tensor d = disp.reshape({pixels}).to(gev_pyramid_[0].scalar_type()).contiguous();
  torch::Tensor out =
      torch::empty({batch_, height_, width_, levels * per_level}, gev_pyramid_[0].options());
  AT_DISPATCH_FLOATING_TYPES(out.scalar_type(), "geo_lookup", [&] {
    std::vector<const scalar_t*> gev, corr;
    std::vector<int64_t> gev_width, corr_width;
    for (int64_t i = 0; i < levels; ++i) {
      // The constructor made every level contiguous: the pointers stay valid with the members.
      gev.push_back(gev_pyramid_[i].data_ptr<scalar_t>());
      corr.push_back(corr_pyramid_[i].data_ptr<scalar_t>());
      gev_width.push_back(gev_pyramid_[i].size(3));
      corr_width.push_back(corr_pyramid_[i].size(3));
    }
    const scalar_t* disparity = d.data_ptr<scalar_t>();
    scalar_t* result = out.data_ptr<scalar_t>();
    at::parallel_for(0, pixels, 256, [&](int64_t begin, int64_t end) {
      for (int64_t p = begin; p < end; ++p) {
        const auto column = static_cast<scalar_t>(p % width_);
        scalar_t* o = result + p * levels * per_level;
        for (int64_t i = 0; i < levels; ++i) {
          const auto scale = static_cast<scalar_t>(int64_t{1} << i);
          const scalar_t centre = disparity[p] / scale;
          const scalar_t* volume = gev[i] + p * groups * gev_width[i];
          constexpr int64_t kAhead = 4;  // pixels; 2 to 16 ran alike
          if (p + kAhead < end) {
            prefetch_rows(gev[i] + (p + kAhead) * groups * gev_width[i], groups * gev_width[i]);
            prefetch_rows(corr[i] + (p + kAhead) * corr_width[i], corr_width[i]);
          }
          for (int64_t g = 0; g < groups; ++g) {
            interpolate_taps(volume + g * gev_width[i], gev_width[i], centre, radius_,
                             o + g * taps);
          }
          interpolate_taps(corr[i] + p * corr_width[i], corr_width[i], column / scale - centre,
                           radius_, o + groups * taps);
          o += per_level;
        }
      }
    });
  });
  return out.permute({0, 3, 1, 2});
}

}  // namespace tistsl::model
