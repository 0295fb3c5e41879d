#include "model/conv2d.h"

#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

namespace tistsl::model {
namespace {

// max |a - b| / max |b|
double relative_error(const torch::Tensor& a, const torch::Tensor& b) {
  return (a.to(torch::kDouble) - b.to(torch::kDouble)).abs().max().item<double>() /
         b.abs().max().item<double>();
}

const std::vector<int64_t> kOnes{1, 1};

// A Winograd-sized problem: 2 x 9 x 48 x 64 x 64 x 64 = 0.23 GFLOP, above the threshold.
struct Problem {
  torch::Tensor x, weight, bias;
};

Problem problem(int64_t batch, int64_t in, int64_t out, torch::MemoryFormat format) {
  torch::manual_seed(7);
  return {torch::randn({batch, in, 48, 64}).contiguous(format),
          torch::randn({out, in, 3, 3}) * 0.05, torch::randn({out})};
}

// oneDNN's Winograd F(4x4,3x3) against LibTorch's convolution, in both layouts, with and without
// a bias: float32 accuracy (about 2e-6 of the largest output here), LibTorch's output layout.
TEST(Conv2d, WinogradMatchesLibTorch) {
  const torch::NoGradGuard no_grad;
  for (const torch::MemoryFormat format :
       {torch::MemoryFormat::ChannelsLast, torch::MemoryFormat::Contiguous}) {
    for (const bool with_bias : {true, false}) {
      const Problem p = problem(2, 64, 80, format);
      const torch::Tensor bias = with_bias ? p.bias : torch::Tensor();
      if (!winograd_applies(p.x, p.weight, kOnes, kOnes, kOnes, 1)) {
        GTEST_SKIP() << "oneDNN has no Winograd kernel on this CPU (or the build lacks oneDNN)";
      }
      const torch::Tensor expected = torch::conv2d(p.x, p.weight, bias, 1, 1);
      const torch::Tensor actual = conv2d(p.x, p.weight, bias, kOnes, kOnes, kOnes, 1);
      ASSERT_EQ(actual.sizes(), expected.sizes());
      EXPECT_LT(relative_error(actual, expected), 2e-5);
      EXPECT_FALSE(torch::equal(actual, expected)) << "the Winograd kernel did not run";
      EXPECT_EQ(actual.suggest_memory_format(), expected.suggest_memory_format());
    }
  }
}

// An image whose Winograd convolution would take more than 64 MiB extra runs in bands of rows,
// each reading a halo row from its neighbours: the same result as one convolution, at the band
// edges too, in both layouts and with a batch.
TEST(Conv2d, WinogradInBandsMatchesLibTorch) {
  const torch::NoGradGuard no_grad;
  torch::manual_seed(3);
  for (const torch::MemoryFormat format :
       {torch::MemoryFormat::ChannelsLast, torch::MemoryFormat::Contiguous}) {
    const torch::Tensor x = torch::randn({2, 64, 252, 640}).contiguous(format);
    const torch::Tensor weight = torch::randn({64, 64, 3, 3}) * 0.05, bias = torch::randn({64});
    const int64_t rows = winograd_band_rows(x, weight);
    if (rows == 0) GTEST_SKIP() << "oneDNN has no Winograd kernel on this CPU";
    EXPECT_LT(rows, x.size(2));
    EXPECT_EQ(rows % 4, 0);
    const torch::Tensor expected = torch::conv2d(x, weight, bias, 1, 1);
    const torch::Tensor actual = conv2d(x, weight, bias, kOnes, kOnes, kOnes, 1);
    EXPECT_LT(relative_error(actual, expected), 2e-5);
    EXPECT_EQ(actual.suggest_memory_format(), expected.suggest_memory_format());
  }
  EXPECT_EQ(winograd_band_rows(torch::randn({1, 64, 48, 64}), torch::randn({64, 64, 3, 3})), 48);
}

// A layer's transformed weight is kept, and made again when the weight changes in place (an
// optimiser step) or is replaced.
TEST(Conv2d, LayerSeesItsWeightChange) {
  const torch::NoGradGuard no_grad;
  torch::nn::Conv2d layer(torch::nn::Conv2dOptions(64, 64, 3).padding(1));
  const Problem p = problem(1, 64, 64, torch::MemoryFormat::ChannelsLast);
  if (!winograd_applies(p.x, layer->weight, kOnes, kOnes, kOnes, 1)) {
    GTEST_SKIP() << "oneDNN has no Winograd kernel on this CPU (or the build lacks oneDNN)";
  }
  const torch::Tensor before = conv2d(*layer, p.x);
  EXPECT_LT(relative_error(before, layer->forward(p.x)), 2e-5);
  layer->weight.mul_(-2);
  const torch::Tensor after = conv2d(*layer, p.x);
  EXPECT_LT(relative_error(after, layer->forward(p.x)), 2e-5);
  layer->weight.set_data(torch::randn_like(layer->weight));
  EXPECT_LT(relative_error(conv2d(*layer, p.x), layer->forward(p.x)), 2e-5);
}

// Training, autocast, small problems and other geometries keep LibTorch's operator.
TEST(Conv2d, GradientsAutocastAndOtherShapesUseLibTorch) {
  const Problem p = problem(1, 64, 64, torch::MemoryFormat::ChannelsLast);
  torch::nn::Conv2d layer(torch::nn::Conv2dOptions(64, 64, 3).padding(1));
  EXPECT_FALSE(winograd_applies(p.x, p.weight, kOnes, kOnes, kOnes, 1));  // grad mode on
  const torch::Tensor trained = conv2d(*layer, p.x);
  EXPECT_TRUE(trained.requires_grad());
  EXPECT_TRUE(torch::equal(trained, layer->forward(p.x)));

  const torch::NoGradGuard no_grad;
  at::autocast::set_cpu_enabled(true);
  EXPECT_FALSE(winograd_applies(p.x, p.weight, kOnes, kOnes, kOnes, 1));
  at::autocast::set_cpu_enabled(false);
  {
    const NoWinogradGuard no_winograd;
    EXPECT_FALSE(winograd_applies(p.x, p.weight, kOnes, kOnes, kOnes, 1));
    EXPECT_TRUE(torch::equal(conv2d(p.x, p.weight, torch::Tensor(), kOnes, kOnes, kOnes, 1),
                             torch::conv2d(p.x, p.weight, {}, 1, 1)));
  }
  EXPECT_EQ(winograd_applies(p.x, p.weight, kOnes, kOnes, kOnes, 1),
            winograd_band_rows(p.x, p.weight) > 0);
  EXPECT_FALSE(winograd_applies(p.x, p.weight, {2, 2}, kOnes, kOnes, 1));
  EXPECT_FALSE(winograd_applies(p.x, p.weight, kOnes, {0, 0}, kOnes, 1));
  EXPECT_FALSE(winograd_applies(p.x.narrow(2, 0, 8).narrow(3, 0, 8), p.weight, kOnes, kOnes,
                                kOnes, 1));  // 19 MFLOP
  EXPECT_FALSE(winograd_applies(p.x.to(torch::kDouble), p.weight.to(torch::kDouble), kOnes,
                                kOnes, kOnes, 1));
}

// Under CPU autocast at inference the weights are converted to bf16 once, not on every call: the
// same bits as autocast's own conversion, for a layer and for explicit (derived) weights, and a
// changed weight is seen.
TEST(Conv2d, AutocastTakesWeightsConvertedOnceWithTheSameResult) {
  torch::manual_seed(8);
  torch::nn::Conv2d layer(torch::nn::Conv2dOptions(16, 8, 3).padding(1));
  const torch::Tensor x = torch::randn({1, 16, 12, 10});
  // No gradient, so autocast's own cache of converted weights skips it.
  const torch::Tensor derived = torch::randn({8, 16, 3, 3});
  const torch::NoGradGuard no_grad;
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(torch::kBFloat16);
  const torch::Tensor reference = layer->forward(x);
  const torch::Tensor got = conv2d(*layer, x);
  EXPECT_EQ(got.scalar_type(), torch::kBFloat16);
  EXPECT_TRUE(torch::equal(got, reference));
  EXPECT_TRUE(torch::equal(conv2d(x, derived, torch::Tensor(), kOnes, kOnes, kOnes, 1),
                           torch::conv2d(x, derived, {}, 1, 1)));
  layer->weight.mul_(2);
  derived.mul_(2);
  at::autocast::clear_cache();  // autocast's own cache of the layer's bf16 weight
  EXPECT_TRUE(torch::equal(conv2d(*layer, x), layer->forward(x)));
  EXPECT_FALSE(torch::equal(conv2d(*layer, x), reference));
  EXPECT_TRUE(torch::equal(conv2d(x, derived, torch::Tensor(), kOnes, kOnes, kOnes, 1),
                           torch::conv2d(x, derived, {}, 1, 1)));
  at::autocast::set_cpu_enabled(false);
  at::autocast::clear_cache();
}

// derive() runs once per change of its sources.
TEST(DerivedWeights, MadeAgainOnlyWhenASourceChanges) {
  const torch::NoGradGuard no_grad;
  const torch::Tensor weight = torch::ones({4, 2, 3, 3});
  const torch::Tensor bias;  // undefined sources count as unchanged
  int calls = 0;
  const auto derive = [&] {
    ++calls;
    return ConvWeights{weight * 2, torch::Tensor()};
  };
  const ConvWeights first = derived_weights("test doubled", {weight, bias}, derive);
  const ConvWeights second = derived_weights("test doubled", {weight, bias}, derive);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(first.weight.is_same(second.weight));
  weight.add_(1);
  const ConvWeights third = derived_weights("test doubled", {weight, bias}, derive);
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(torch::equal(third.weight, torch::full({4, 2, 3, 3}, 4.0)));
  derived_weights("test tripled", {weight, bias}, derive);
  EXPECT_EQ(calls, 3);
}

}  // namespace
}  // namespace tistsl::model
