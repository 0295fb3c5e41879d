#include "model/loss.h"

#include <cmath>

namespace tistsl::model {

double iteration_weight(int64_t i, int64_t n, double gamma) {
  if (n <= 1) return 1.0;  // the official formula divides by n - 1
  const double adjusted = std::pow(gamma, 15.0 / static_cast<double>(n - 1));
  return std::pow(adjusted, static_cast<double>(n - 1 - i));
}

namespace {

// Mean of `error` over the mask, weighted when `weight` is defined: sum(w * e) / count.
torch::Tensor masked_mean(const torch::Tensor& error, const torch::Tensor& mask,
                          const torch::Tensor& weight, const torch::Tensor& count) {
  const torch::Tensor weighted = weight.defined() ? error * weight : error;
  return torch::where(mask, weighted, torch::zeros_like(weighted)).sum() / count;
}

}  // namespace

torch::Tensor sequence_loss(const Prediction& prediction, const torch::Tensor& gt,
                            const torch::Tensor& valid, const SequenceLossOptions& options,
                            const torch::Tensor& weight) {
  TORCH_CHECK(prediction.init_disparity.defined() && !prediction.iterations.empty(),
              "sequence_loss needs training outputs (initial disparity and every iteration)");
  TORCH_CHECK(gt.sizes() == prediction.final().sizes(), "ground truth ", gt.sizes(),
              " does not match the prediction ", prediction.final().sizes());
  const torch::Tensor mask = (valid >= 0.5) & (gt.abs() < options.max_disp);
  const torch::Tensor count = mask.sum().to(gt.scalar_type());
  if (count.item<double>() == 0) return (prediction.final() * 0).sum();
  const torch::Tensor init_error = torch::nn::functional::smooth_l1_loss(
      prediction.init_disparity, gt,
      torch::nn::functional::SmoothL1LossFuncOptions().reduction(torch::kNone));
  torch::Tensor loss = masked_mean(init_error, mask, weight, count);
  const int64_t n = static_cast<int64_t>(prediction.iterations.size());
  for (int64_t i = 0; i < n; ++i) {
    const torch::Tensor error = (prediction.iterations[i] - gt).abs();
    loss = loss + iteration_weight(i, n, options.gamma) * masked_mean(error, mask, weight, count);
  }
  return loss;
}

}  // namespace tistsl::model
