#include "stages/network/op_profiler.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <string>
#include <vector>

#include "model/conv2d.h"

namespace tistsl::stages {
namespace {

bool lists(const std::vector<OpStat>& stats, const std::string& name) {
  return std::any_of(stats.begin(), stats.end(),
                     [&](const OpStat& s) { return s.name == name && s.calls == 1; });
}

// The other operators by input shapes: kept only when asked, the convolutions left to their own
// listing.
TEST(OpProfiler, ListsOtherOperatorsByInputShapesWhenAsked) {
  const torch::Tensor a = torch::ones({2, 3}), b = torch::ones({2, 5});
  const torch::Tensor image = torch::ones({1, 2, 6, 6}), weight = torch::ones({4, 2, 3, 3});
  {
    OpProfiler profiler(/*count_flop=*/true, /*other_shapes=*/true);
    torch::cat({a, b}, 1);
    torch::conv2d(image, weight);
    const std::vector<OpStat> others = profiler.other_stats();
    EXPECT_TRUE(lists(others, "aten::cat [2, 3] [2, 5]"));
    for (const OpStat& s : others) EXPECT_EQ(s.name.rfind("aten::conv", 0), std::string::npos);
    EXPECT_TRUE(lists(profiler.convolution_stats(), "conv [1, 2, 6, 6] * [4, 2, 3, 3]"));
  }
  OpProfiler profiler(/*count_flop=*/true);
  torch::cat({a, b}, 1);
  EXPECT_TRUE(profiler.other_stats().empty());
}

// The Winograd convolution counts as the direct convolution it replaces: its arithmetic and its
// shape, marked "wino".
TEST(OpProfiler, CountsTheWinogradConvolutionAsTheDirectOne) {
  const torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, 64, 48, 64}), weight = torch::randn({32, 64, 3, 3});
  const std::vector<int64_t> ones{1, 1};
  if (!model::winograd_applies(x, weight, ones, ones, ones, 1)) {
    GTEST_SKIP() << "oneDNN has no Winograd kernel on this CPU (or the build lacks oneDNN)";
  }
  OpProfiler profiler(/*count_flop=*/true);
  model::conv2d(x, weight, {}, ones, ones, ones, 1);
  EXPECT_DOUBLE_EQ(profiler.flop(), 2.0 * 48 * 64 * 32 * 64 * 9);
  EXPECT_TRUE(lists(profiler.convolution_stats(), "wino [1, 64, 48, 64] * [32, 64, 3, 3]"));
}

}  // namespace
}  // namespace tistsl::stages
