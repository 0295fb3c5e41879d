// The temporal fusion's inference kernels (model/fusion_kernels.h) against LibTorch's mean, amax,
// add_ and the 1x1 convolution of the concatenation, in both layouts and both types.
#include <gtest/gtest.h>

#include <ATen/autocast_mode.h>

#include <vector>

#include "model/fusion_kernels.h"

namespace tistsl::model {
namespace {

constexpr auto kChannelsLast = torch::MemoryFormat::ChannelsLast;
constexpr auto kContiguous = torch::MemoryFormat::Contiguous;

torch::Tensor reference_statistics(const torch::Tensor& x) {
  const torch::Tensor wide = x.to(torch::kDouble);
  return torch::stack({wide.mean({0, 2, 3}), wide.amax({0, 2, 3})});
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a.to(torch::kDouble) - b.to(torch::kDouble)).abs().max().item<double>();
}

// Sizes whose pixel counts are not multiples of the 16 lanes or the 256-pixel blocks.
const std::vector<std::vector<int64_t>> kShapes = {
    {1, 24, 17, 23}, {1, 64, 32, 40}, {1, 3, 1, 5}, {1, 8, 40, 70}};

TEST(ChannelStatistics, MeanAndMaxOfEveryChannelInBothLayoutsAndTypes) {
  torch::manual_seed(21);
  for (const auto& shape : kShapes) {
    for (const auto format : {kChannelsLast, kContiguous}) {
      for (const auto type : {torch::kFloat32, torch::kBFloat16}) {
        // An offset so that the means are not all near zero, where an absolute tolerance hides
        // a wrong sum.
        const torch::Tensor x = (torch::randn(shape) * 2 + 3).to(type).contiguous(format);
        const torch::Tensor got = channel_statistics(x);
        ASSERT_EQ(got.scalar_type(), torch::kFloat32);
        ASSERT_EQ(got.sizes(), torch::IntArrayRef({2, shape[1]}));
        const torch::Tensor expected = reference_statistics(x);
        EXPECT_LT(max_diff(got[0], expected[0]), 1e-5) << shape << " " << format << " " << type;
        EXPECT_EQ(max_diff(got[1], expected[1]), 0.0) << shape << " " << format << " " << type;
      }
    }
  }
}

TEST(ChannelStatistics, OtherTypesAndLayoutsTakeLibTorch) {
  const torch::Tensor x = torch::randn({1, 5, 6, 7}, torch::kDouble);
  const torch::Tensor got = channel_statistics(x);
  EXPECT_EQ(got.scalar_type(), torch::kDouble);
  EXPECT_LT(max_diff(got, reference_statistics(x)), 1e-12);
  const torch::Tensor strided = torch::randn({1, 5, 6, 14}).slice(3, 0, 14, 2);  // not dense
  EXPECT_LT(max_diff(channel_statistics(strided), reference_statistics(strided)), 1e-5);
  const torch::Tensor batch = torch::randn({2, 5, 6, 7});
  EXPECT_EQ(channel_statistics(batch).sizes(), torch::IntArrayRef({2, 5}));
}

TEST(AddAndPool, TheBitsOfAddAndTheStatisticsOfTheSum) {
  torch::manual_seed(22);
  for (const auto& shape : kShapes) {
    for (const auto format : {kChannelsLast, kContiguous}) {
      for (const auto type : {torch::kFloat32, torch::kBFloat16}) {
        const torch::Tensor a = torch::randn(shape).to(type).contiguous(format);
        const torch::Tensor b = torch::randn(shape).to(type).contiguous(format);
        torch::Tensor sum = a.clone();
        const torch::Tensor pooled = add_and_pool(sum, b);
        const torch::Tensor expected = a.clone().add_(b);
        EXPECT_TRUE(torch::equal(sum, expected)) << shape << " " << format << " " << type;
        EXPECT_LT(max_diff(pooled[0], reference_statistics(expected)[0]), 1e-5);
        EXPECT_EQ(max_diff(pooled[1], reference_statistics(expected)[1]), 0.0);
      }
    }
  }
}

TEST(PairedConv1x1, TheConvolutionOfTheConcatenationAndItsStatistics) {
  torch::manual_seed(23);
  for (const auto format : {kChannelsLast, kContiguous}) {
    const torch::Tensor h = torch::randn({1, 24, 9, 13}).contiguous(format);
    const torch::Tensor other = torch::randn({1, 24, 9, 13}).contiguous(format);
    const torch::Tensor weight = torch::randn({24, 48, 1, 1}) * 0.2;
    const torch::Tensor bias = torch::randn({24});
    torch::Tensor pooled;
    const torch::Tensor got = paired_conv1x1(h, other, weight, bias, &pooled);
    if (!got.defined()) GTEST_SKIP() << "built without oneDNN's headers";
    const torch::Tensor expected = torch::conv2d(torch::cat({h, other}, 1), weight, bias);
    EXPECT_LT(max_diff(got, expected), 1e-5) << format;
    EXPECT_TRUE(got.is_contiguous(format));
    EXPECT_LT(max_diff(pooled[0], reference_statistics(expected)[0]), 1e-5);
    EXPECT_LT(max_diff(pooled[1], reference_statistics(expected)[1]), 1e-5);
    EXPECT_GT(expected.abs().max().item<double>(), 0.5);  // not a comparison of zeros
  }
}

TEST(PairedConv1x1, DeclinesWhatItDoesNotCompute) {
  const torch::Tensor h = torch::randn({1, 8, 5, 6});
  const torch::Tensor weight = torch::randn({8, 16, 1, 1});
  const torch::Tensor bias = torch::randn({8});
  EXPECT_FALSE(paired_conv1x1(h.to(torch::kBFloat16), h.to(torch::kBFloat16), weight, bias,
                              nullptr)
                   .defined());
  EXPECT_FALSE(paired_conv1x1(h, h, torch::randn({8, 8, 1, 1}), bias, nullptr).defined());
  EXPECT_FALSE(paired_conv1x1(h, h.contiguous(kChannelsLast), weight, bias, nullptr).defined());
  const bool was_enabled = at::autocast::is_cpu_enabled();
  at::autocast::set_cpu_enabled(true);  // autocast would run the convolution in bf16
  EXPECT_FALSE(paired_conv1x1(h, h, weight, bias, nullptr).defined());
  at::autocast::set_cpu_enabled(was_enabled);
}

}  // namespace
}  // namespace tistsl::model
