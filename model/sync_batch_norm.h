// BatchNorm3d whose batch statistics span every process that trains together (data-parallel
// training, stages/training/data_parallel.h). IGEV's freeze_bn leaves BatchNorm3d in training
// mode, where it normalises with the statistics of the batch it sees; with the batch split over
// ranks each rank would otherwise normalise its shard alone, and two ranks with one sample each
// would not train as one process with both samples. Synchronised, they do (to rounding).
//
// The model layer knows nothing of c10d: the caller supplies the cross-rank sum.
#pragma once

#include <torch/torch.h>

#include <functional>

namespace tistsl::model {

// Returns the elementwise sum of `local` over every rank (a new tensor, same shape; not
// differentiable). Every rank must call it in the same order with the same shapes.
using CrossRankSum = std::function<torch::Tensor(const torch::Tensor& local)>;

// Training-mode batch norm of x [N,C,D,H,W] with `bn`'s affine parameters and running statistics,
// the mean and the biased variance taken over every rank's N*D*H*W values per channel (two-pass,
// in double), the running variance updated with the unbiased global variance, as
// torch::batch_norm does for one batch. Differentiable: gradients reaching the local sums are
// summed over the ranks in the backward pass, so each rank's parameter gradients are its share of
// the gradient of the sum of every rank's loss.
torch::Tensor synchronized_batch_norm3d(const torch::Tensor& x, torch::nn::BatchNorm3dImpl& bn,
                                        const CrossRankSum& sum);

// Makes every BasicConv3d under `module` normalise with synchronised statistics while in training
// mode (an empty `sum` restores per-process statistics). `sum` must outlive the module's use.
void synchronize_batch_norm3d(torch::nn::Module& module, const CrossRankSum& sum);

}  // namespace tistsl::model
