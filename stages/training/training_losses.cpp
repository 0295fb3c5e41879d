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
                                     const model::SequenceLossOptions& options,
                                     const std::vector<torch::Tensor>& valid) {
  if (student.size() != targets.size() || (!weights.empty() && weights.size() != targets.size()) ||
      (!valid.empty() && valid.size() != targets.size())) {
    throw std::invalid_argument("clip loss: " + std::to_string(student.size()) +
                                " student frames, " + std::to_string(targets.size()) +
                                " targets and " + std::to_string(weights.size()) + " weights");
  }
  if (student.empty()) throw std::invalid_argument("clip loss: the clip has no frame");
  torch::Tensor loss;
  for (std::size_t t = 0; t < student.size(); ++t) {
    const torch::Tensor target = targets[t].detach();
    const torch::Tensor known = valid.empty() ? torch::ones_like(target) : valid[t].detach();
    const torch::Tensor weight = weights.empty() ? torch::Tensor() : weights[t].detach();
    const torch::Tensor term = model::sequence_loss(student[t], target, known, options, weight);
    loss = loss.defined() ? loss + term : term;
  }
  return loss;
}

torch::Tensor clip_ground_truth_loss(const std::vector<model::Prediction>& student,
                                     const torch::Tensor& gt, const torch::Tensor& valid,
                                     const model::SequenceLossOptions& options) {
  if (!gt.defined() || !valid.defined() || static_cast<int64_t>(student.size()) != gt.size(0) ||
      valid.size(0) != gt.size(0)) {
    throw std::invalid_argument(
        "clip ground-truth loss: " + std::to_string(student.size()) + " student frames but " +
        (gt.defined() ? std::to_string(gt.size(0)) : "no") + " ground-truth frames");
  }
  if (student.empty()) throw std::invalid_argument("clip ground-truth loss: the clip has no frame");
  torch::Tensor loss;
  for (std::size_t t = 0; t < student.size(); ++t) {
    const auto i = static_cast<int64_t>(t);
    const torch::Tensor term = model::sequence_loss(student[t], gt[i], valid[i], options);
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
