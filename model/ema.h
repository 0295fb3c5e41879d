// Exponential moving average of a student into a teacher (paper Eq. 7).
#pragma once

#include <torch/torch.h>

namespace tistsl::model {

// theta_teacher = momentum * theta_teacher + (1 - momentum) * theta_student for every parameter;
// buffers (BatchNorm statistics) are copied. Both modules must have the same structure; the
// student is read only. momentum in [0, 1]; throws std::invalid_argument otherwise, and
// std::runtime_error naming the first key that differs in name or shape.
void ema_update(torch::nn::Module& teacher, const torch::nn::Module& student, double momentum);

}  // namespace tistsl::model
