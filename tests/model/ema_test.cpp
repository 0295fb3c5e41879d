#include "model/ema.h"

#include <gtest/gtest.h>

namespace tistsl::model {
namespace {

struct TinyImpl : torch::nn::Module {
  explicit TinyImpl(int64_t channels = 2) {
    conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(1, channels, 1)));
    bn = register_module("bn", torch::nn::BatchNorm2d(channels));
  }
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
};
TORCH_MODULE(Tiny);

void fill(Tiny& module, float value) {
  torch::NoGradGuard no_grad;
  for (auto& p : module->parameters()) p.fill_(value);
  module->bn->running_mean.fill_(value);
}

TEST(Ema, BlendsParametersAndCopiesBuffers) {
  Tiny teacher, student;
  fill(teacher, 1.0f);
  fill(student, 3.0f);
  ema_update(*teacher, *student, 0.9);
  for (const auto& p : teacher->parameters()) {
    EXPECT_TRUE(torch::allclose(p, torch::full_like(p, 0.9 * 1.0 + 0.1 * 3.0)));
  }
  EXPECT_TRUE(torch::allclose(teacher->bn->running_mean, torch::full({2}, 3.0f)));
  for (const auto& p : student->parameters())
    EXPECT_TRUE(torch::allclose(p, torch::full_like(p, 3.0)));
}

TEST(Ema, MomentumOneKeepsTeacherAndZeroCopiesStudent) {
  Tiny teacher, student;
  fill(teacher, 1.0f);
  fill(student, 3.0f);
  ema_update(*teacher, *student, 1.0);
  EXPECT_EQ(teacher->conv->weight.max().item<float>(), 1.0f);
  ema_update(*teacher, *student, 0.0);
  EXPECT_EQ(teacher->conv->weight.min().item<float>(), 3.0f);
}

TEST(Ema, DoesNotTrackGradients) {
  Tiny teacher, student;
  ema_update(*teacher, *student, 0.5);
  EXPECT_FALSE(teacher->conv->weight.grad().defined());
  EXPECT_TRUE(teacher->conv->weight.requires_grad());
}

TEST(Ema, RejectsBadMomentumAndMismatchedModules) {
  Tiny teacher, student, wider(3);
  EXPECT_THROW(ema_update(*teacher, *student, 1.5), std::invalid_argument);
  EXPECT_THROW(ema_update(*teacher, *student, -0.1), std::invalid_argument);
  try {
    ema_update(*teacher, *wider, 0.9);
    FAIL() << "expected a mismatch error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("conv.weight"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace tistsl::model
