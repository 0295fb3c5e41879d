#include "stages/training/training_losses.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

torch::Tensor st_cfm_weight(const torch::Tensor& forward, const torch::Tensor& backward, double eps,
                            double tau) {
  if (!(std::isfinite(eps) && eps > 0 && std::isfinite(tau) && tau >= 0)) {
    throw std::invalid_argument("ST-CFM needs finite eps > 0 and tau >= 0, got eps " +
                                std::to_string(eps) + " and tau " + std::to_string(tau));
  }
  return torch::sigmoid(-eps * ((forward - backward).abs() - tau));
}

torch::Tensor clip_distillation_loss(const std::vector<model::Prediction>& student,
                                     const std::vector<torch::Tensor>& targets,
                                     const std::vector<torch::Tensor>& weights,
                                     const model::SequenceLossOptions& options) {
  if (student.size() != targets.size() || (!weights.empty() && weights.size() != targets.size())) {
    throw std::invalid_argument("clip loss: " + std::to_string(student.size()) +
                                " student frames, " + std::to_string(targets.size()) +
                                " targets and " + std::to_string(weights.size()) + " weights");
  }
  if (student.empty()) throw std::invalid_argument("clip loss: the clip has no frame");
  torch::Tensor loss;
  for (std::size_t t = 0; t < student.size(); ++t) {
    const torch::Tensor target = targets[t].detach();
    const torch::Tensor valid = torch::ones_like(target);
    const torch::Tensor weight = weights.empty() ? torch::Tensor() : weights[t].detach();
    const torch::Tensor term = model::sequence_loss(student[t], target, valid, options, weight);
    loss = loss.defined() ? loss + term : term;
  }
  return loss;
}

double mean_end_point_error(const torch::Tensor& prediction, const torch::Tensor& gt,
                            const torch::Tensor& valid, double max_disp) {
  torch::NoGradGuard no_grad;
  const torch::Tensor mask = (valid >= 0.5) & (gt.abs() < max_disp);
  const double count = mask.sum().item<double>();
  if (count == 0) return 0.0;
  return torch::where(mask, (prediction - gt).abs(), torch::zeros_like(gt)).sum().item<double>() /
         count;
}

}  // namespace tistsl::stages
