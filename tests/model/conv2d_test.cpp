#include "model/conv2d.h"

#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <thread>

#include "model/direct_conv.h"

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

// conv2d_relu against LibTorch's convolution and ReLU: the Winograd kernel with its ReLU post-op
// (3x3), oneDNN's direct convolution with it (1x1, 7x7 with one input channel, stride 2), in both
// layouts, with and without a bias.
TEST(Conv2dRelu, MatchesTheConvolutionThenTheReLU) {
  const torch::NoGradGuard no_grad;
  torch::manual_seed(9);
  struct Shape {
    int64_t in, out, kernel, stride, padding;
  };
  for (const Shape& shape : {Shape{64, 80, 3, 1, 1}, Shape{162, 64, 1, 1, 0},
                             Shape{1, 64, 7, 1, 3}, Shape{32, 48, 3, 2, 1}}) {
    for (const torch::MemoryFormat format :
         {torch::MemoryFormat::ChannelsLast, torch::MemoryFormat::Contiguous}) {
      for (const bool with_bias : {true, false}) {
        // One image, as the network runs them (oneDNN has only its reference kernel for a
        // batch of one-channel images in channels-last).
        const torch::Tensor x = torch::randn({1, shape.in, 48, 64}).contiguous(format);
        const torch::Tensor weight =
            torch::randn({shape.out, shape.in, shape.kernel, shape.kernel}) * 0.05;
        const torch::Tensor bias = with_bias ? torch::randn({shape.out}) : torch::Tensor();
        const std::vector<int64_t> stride{shape.stride, shape.stride};
        const std::vector<int64_t> padding{shape.padding, shape.padding};
        const torch::Tensor expected =
            torch::conv2d(x, weight, bias, stride, padding).relu_();
        const torch::Tensor actual = conv2d_relu(x, weight, bias, stride, padding, kOnes, 1);
        ASSERT_EQ(actual.sizes(), expected.sizes());
        EXPECT_LT(relative_error(actual, expected), 2e-5) << shape.in << " -> " << shape.out;
        EXPECT_EQ(actual.suggest_memory_format(), expected.suggest_memory_format());
        EXPECT_GT((expected == 0).sum().item<int64_t>(), 0);  // the ReLU clipped something
        // The network's layout; in NCHW oneDNN may have only its reference kernel (7x7 here),
        // and conv2d_relu then takes LibTorch's convolution and a ReLU.
        if ((shape.kernel != 3 || shape.stride != 1) &&
            format == torch::MemoryFormat::ChannelsLast) {
          const torch::Tensor direct = direct_conv2d_relu(x, weight, bias, stride, padding, kOnes);
          if (!direct.defined()) GTEST_SKIP() << "no oneDNN direct kernel (or no oneDNN headers)";
          EXPECT_LT(relative_error(direct, expected), 1e-5);
        }
      }
    }
  }
}

// Under CPU autocast the fused direct convolution gives autocast's bits (a bf16 output, its ReLU
// on the float32 accumulator commutes with the rounding); with gradients it is the convolution and
// ReLU LibTorch differentiates.
TEST(Conv2dRelu, AutocastBitsAndGradients) {
  torch::manual_seed(10);
  torch::nn::Conv2d layer(torch::nn::Conv2dOptions(64, 96, 3).padding(1));
  const torch::Tensor x =
      torch::randn({1, 64, 32, 40}).contiguous(torch::MemoryFormat::ChannelsLast);
  {
    const torch::NoGradGuard no_grad;
    at::autocast::set_cpu_enabled(true);
    at::autocast::set_autocast_cpu_dtype(torch::kBFloat16);
    const torch::Tensor expected = layer->forward(x).relu_();
    const torch::Tensor actual = conv2d_relu(*layer, x);
    at::autocast::set_cpu_enabled(false);
    at::autocast::clear_cache();
    EXPECT_EQ(actual.scalar_type(), torch::kBFloat16);
    EXPECT_TRUE(torch::equal(actual, expected));
    const torch::Tensor weight = layer->weight.to(torch::kBFloat16);
    if (!direct_conv2d_relu(x.to(torch::kBFloat16), weight, layer->bias.to(torch::kBFloat16),
                            kOnes, kOnes, kOnes)
             .defined()) {
      GTEST_SKIP() << "no oneDNN direct bf16 kernel (or no oneDNN headers)";
    }
  }
  const torch::Tensor leaf = x.clone().requires_grad_(true);
  const torch::Tensor y = conv2d_relu(*layer, leaf);
  ASSERT_TRUE(y.requires_grad());
  y.sum().backward();
  const torch::Tensor reference_leaf = x.clone().requires_grad_(true);
  layer->forward(reference_leaf).relu().sum().backward();
  EXPECT_LT(relative_error(leaf.grad(), reference_leaf.grad()), 1e-5);
}

// Two threads running the same fused layer at once (FVP and BVP in bidirectional mode) get the
// single thread's bits: each call has its own scratchpad.
TEST(Conv2dRelu, ConcurrentCallsOfOneLayerAgree) {
  torch::manual_seed(11);
  const torch::Tensor weight = torch::randn({128, 128, 3, 3}).mul_(0.05).to(torch::kBFloat16);
  const torch::Tensor bias = torch::randn({128}).to(torch::kBFloat16);
  std::vector<torch::Tensor> inputs, expected;
  const torch::NoGradGuard no_grad;
  for (int i = 0; i < 2; ++i) {
    inputs.push_back(torch::randn({1, 128, 64, 80})
                         .to(torch::kBFloat16)
                         .contiguous(torch::MemoryFormat::ChannelsLast));
    expected.push_back(conv2d_relu(inputs[i], weight, bias, kOnes, kOnes, kOnes, 1));
  }
  if (!direct_conv2d_relu(inputs[0], weight, bias, kOnes, kOnes, kOnes).defined()) {
    GTEST_SKIP() << "no oneDNN direct bf16 kernel (or no oneDNN headers)";
  }
  std::vector<int> mismatches(2, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < 2; ++i) {
    threads.emplace_back([&, i] {
      const torch::NoGradGuard no_grad_here;
      for (int rep = 0; rep < 20; ++rep) {
        const torch::Tensor got = conv2d_relu(inputs[i], weight, bias, kOnes, kOnes, kOnes, 1);
        if (!torch::equal(got, expected[i])) ++mismatches[i];
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches[0], 0);
  EXPECT_EQ(mismatches[1], 0);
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
