#include "pipeline/memory_policy.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>

namespace tistsl::pipeline {
namespace {

class CachingAllocator : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* policy = std::getenv("TISTSL_ALLOCATOR");
        policy && std::string(policy) == "system") {
      GTEST_SKIP() << "TISTSL_ALLOCATOR=system: the caching allocator is disabled";
    }
    install_caching_allocator();
  }
};

TEST_F(CachingAllocator, ReusesFreedBlocksOfTheSameSize) {
  void* first = nullptr;
  {
    const torch::Tensor a = torch::ones({1 << 20});  // 4 MiB
    first = a.data_ptr();
  }
  EXPECT_GE(cached_free_bytes(), size_t{4} << 20);
  const torch::Tensor b = torch::zeros({1 << 20});
  EXPECT_EQ(b.data_ptr(), first);
  EXPECT_EQ(b.sum().item<float>(), 0.0f);  // reused memory is initialised like any other
}

TEST_F(CachingAllocator, SmallTensorsAndOneDnnBuffersWork) {
  const torch::Tensor small = torch::arange(10, torch::kFloat32);
  EXPECT_EQ(small.sum().item<float>(), 45.0f);
  // oneDNN allocates and frees its own buffers through the allocator's raw interface.
  const torch::Tensor x = torch::ones({1, 64, 96, 96});
  const torch::Tensor w = torch::ones({64, 64, 3, 3});
  for (int i = 0; i < 3; ++i) {
    const torch::Tensor y = torch::conv2d(x, w, {}, 1, 1);
    EXPECT_EQ(y[0][0][50][50].item<float>(), 64.0f * 9.0f);
    EXPECT_EQ(y[0][0][0][0].item<float>(), 64.0f * 4.0f);  // zero padding at the corner
  }
}

TEST_F(CachingAllocator, InstallingTwiceIsHarmless) {
  install_caching_allocator();
  const torch::Tensor a = torch::full({1 << 18}, 2.0f);
  EXPECT_EQ(a.sum().item<float>(), 2.0f * (1 << 18));
}

}  // namespace
}  // namespace tistsl::pipeline
