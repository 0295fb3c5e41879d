#include "model/sync_batch_norm.h"

#include "model/blocks.h"

namespace tistsl::model {

namespace {

// `local` summed over the ranks, with the gradient that reaches the result summed over the ranks
// on its way back to `local` (each rank's result feeds every rank's loss).
torch::Tensor summed_over_ranks(const torch::Tensor& local, const CrossRankSum& sum) {
  if (local.requires_grad()) {
    local.register_hook([sum](const torch::Tensor& grad) { return sum(grad); });
  }
  return local + (sum(local.detach()) - local.detach());
}

}  // namespace

torch::Tensor synchronized_batch_norm3d(const torch::Tensor& x, torch::nn::BatchNorm3dImpl& bn,
                                        const CrossRankSum& sum) {
  TORCH_CHECK(x.dim() == 5, "synchronized_batch_norm3d expects [N,C,D,H,W], got ", x.sizes());
  const int64_t channels = x.size(1);
  const std::vector<int64_t> dims{0, 2, 3, 4};
  const std::vector<int64_t> shape{1, channels, 1, 1, 1};
  const torch::Tensor x64 = x.to(torch::kDouble);
  // The count rides with the first sum: [sum_c..., count].
  const torch::Tensor count = torch::full({1}, static_cast<double>(x.numel() / channels),
                                          x64.options().requires_grad(false));
  const torch::Tensor first = summed_over_ranks(torch::cat({x64.sum(dims), count}), sum);
  const torch::Tensor n = first.slice(0, channels).detach();
  const torch::Tensor mean = first.slice(0, 0, channels) / n;
  const torch::Tensor centered = x64 - mean.view(shape);
  const torch::Tensor variance = summed_over_ranks(centered.square().sum(dims), sum) / n;
  const auto& options = bn.options;
  const double eps = options.eps();
  torch::Tensor y = centered * torch::rsqrt(variance + eps).view(shape);
  if (options.affine()) y = y * bn.weight.to(torch::kDouble).view(shape) +
                            bn.bias.to(torch::kDouble).view(shape);
  if (options.track_running_stats()) {
    torch::NoGradGuard no_grad;
    const double momentum = options.momentum().value_or(0.1);
    const double total = n.item<double>();
    const torch::Tensor unbiased = variance.detach() * (total / std::max(total - 1.0, 1.0));
    bn.running_mean.mul_(1.0 - momentum).add_(mean.detach().to(bn.running_mean.dtype()), momentum);
    bn.running_var.mul_(1.0 - momentum).add_(unbiased.to(bn.running_var.dtype()), momentum);
    bn.num_batches_tracked.add_(1);
  }
  return y.to(x.scalar_type());
}

void synchronize_batch_norm3d(torch::nn::Module& module, const CrossRankSum& sum) {
  for (const auto& child : module.modules(/*include_self=*/true)) {
    if (auto* conv = child->as<BasicConv3dImpl>()) conv->cross_rank_sum = sum;
  }
}

}  // namespace tistsl::model
