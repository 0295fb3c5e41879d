#include "model/ema.h"

#include <stdexcept>
#include <string>

namespace tistsl::model {

namespace {

void check_same(const std::string& kind, const torch::OrderedDict<std::string, torch::Tensor>& a,
                const torch::OrderedDict<std::string, torch::Tensor>& b) {
  if (a.size() != b.size()) {
    throw std::runtime_error("ema: teacher has " + std::to_string(a.size()) + " " + kind +
                             ", student " + std::to_string(b.size()));
  }
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].key() != b[i].key() || a[i].value().sizes() != b[i].value().sizes()) {
      throw std::runtime_error("ema: teacher and student differ at " + kind + " '" + a[i].key() +
                               "'");
    }
  }
}

}  // namespace

void ema_update(torch::nn::Module& teacher, const torch::nn::Module& student, double momentum) {
  if (!(momentum >= 0.0 && momentum <= 1.0)) {
    throw std::invalid_argument("ema momentum must be in [0, 1], got " + std::to_string(momentum));
  }
  const auto teacher_params = teacher.named_parameters();
  const auto student_params = student.named_parameters();
  const auto teacher_buffers = teacher.named_buffers();
  const auto student_buffers = student.named_buffers();
  check_same("parameters", teacher_params, student_params);
  check_same("buffers", teacher_buffers, student_buffers);
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < teacher_params.size(); ++i) {
    teacher_params[i].value().mul_(momentum).add_(student_params[i].value(), 1.0 - momentum);
  }
  for (size_t i = 0; i < teacher_buffers.size(); ++i) {
    teacher_buffers[i].value().copy_(student_buffers[i].value());
  }
}

}  // namespace tistsl::model
