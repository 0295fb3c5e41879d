// The combined geometry encoding volume and its per-iteration lookup (official core/geometry.py).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace tistsl::model {

// Built once per frame from the 1/4 matching features and the geometry encoding volume (GEV);
// each GRU iteration samples 2r+1 taps around the current disparity at every pyramid level, from
// the GEV (along its disparity axis) and from the all-pairs correlation (along the right image's
// x). Nothing is detached: gradients reach the GEV and the features through the lookups.
// Not a module: it holds no parameters. Immutable after construction, so concurrent lookups are
// safe.
class CombinedGeoEncodingVolume {
 public:
  // match_left/right [B,C,H,W] (1/4), gev [B,8,D,H,W].
  CombinedGeoEncodingVolume(const torch::Tensor& match_left, const torch::Tensor& match_right,
                            const torch::Tensor& gev, int64_t radius, int64_t levels);

  // disp [B,1,H,W] in 1/4 pixels -> [B, levels*(2r+1)*(8+1), H, W], channel layout per level:
  // GEV taps (group-major, 8*(2r+1)), then correlation taps (2r+1). The result has
  // channels-last strides (it is gathered per pixel); callers choose the layout they convolve in.
  // On the CPU without gradients, one pass over the pixels (about 10x faster than the sampler);
  // otherwise lookup_sampled.
  torch::Tensor lookup(const torch::Tensor& disp) const;
  // The official code's way, through grid_sample: differentiable, any device.
  torch::Tensor lookup_sampled(const torch::Tensor& disp) const;

 private:
  int64_t radius_;
  int64_t batch_, height_, width_;
  std::vector<torch::Tensor> gev_pyramid_;   // [B*H*W, 8, 1, D / 2^i], each level contiguous
  std::vector<torch::Tensor> corr_pyramid_;  // [B*H*W, 1, 1, W / 2^i], each level contiguous
  torch::Tensor coords_;                     // [B*H*W,1,1,1] left-pixel x

  torch::Tensor lookup_cpu(const torch::Tensor& disp) const;
};

// Official `bilinear_sampler` along x on an H=1 image: x in pixels of the sampled axis,
// align_corners, zero outside. img [N,C,1,W], x [N,1,K,1] -> [N,C,1,K]
torch::Tensor sample_along_x(const torch::Tensor& img, const torch::Tensor& x);

// The pyramid's next level: avg_pool2d with kernel and stride (1, 2) on [N,C,1,W], same numbers,
// as a contiguous [N,C,1,W/2]. Differentiable.
torch::Tensor pool_pairs(const torch::Tensor& x);

}  // namespace tistsl::model
