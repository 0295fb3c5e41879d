#include "stages/precision.h"

#include <gtest/gtest.h>

#include "model/safetensors.h"
#include "model/tis_stereo.h"
#include "model/weights.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

TEST(Precision, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(parse_precision("fp32"), Precision::kFloat32);
  EXPECT_EQ(parse_precision("bf16"), Precision::kBFloat16);
  EXPECT_THROW(parse_precision("fp16"), std::invalid_argument);
}

TEST(Precision, ScopeRestoresAutocastState) {
  {
    const PrecisionScope scope(Precision::kBFloat16, torch::kCPU);
    const torch::Tensor y = torch::conv2d(torch::ones({1, 2, 4, 4}), torch::ones({1, 2, 1, 1}));
    EXPECT_EQ(y.scalar_type(), torch::kBFloat16);
  }
  const torch::Tensor y = torch::conv2d(torch::ones({1, 2, 4, 4}), torch::ones({1, 2, 1, 1}));
  EXPECT_EQ(y.scalar_type(), torch::kFloat32);
}

// The accuracy bar for bf16 inference: within 0.1 px mean absolute difference of fp32 on
// the parity cases (official weights layout, 4 iterations as in their test-mode output).
TEST(Precision, Bf16DisparityStaysCloseToFp32OnTheParityCases) {
  TISTSL_REQUIRE_SHARED(shared);
  const std::string dir = shared + "/fixtures/igev_parity/";
  model::TisStereo network;
  model::load_weights(*network, dir + "weights.safetensors");
  network->eval();
  c10::InferenceMode inference;
  for (const std::string name : {"cones_64x128", "teddy_128x256"}) {
    const auto fixture = model::read_safetensors(dir + name + ".safetensors").tensors;
    const torch::Tensor& left = fixture.at("input.left");
    const torch::Tensor& right = fixture.at("input.right");
    const torch::Tensor fp32 = network->forward(left, right, 4).final();
    torch::Tensor bf16;
    {
      const PrecisionScope scope(Precision::kBFloat16, torch::kCPU);
      bf16 = network->forward(left, right, 4).final().to(torch::kFloat32);
    }
    const double mean = (bf16 - fp32).abs().mean().item<double>();
    EXPECT_LT(mean, 0.1) << name;
    RecordProperty(name + "_bf16_mean_abs_px", std::to_string(mean));
  }
}

}  // namespace
}  // namespace tistsl::stages
