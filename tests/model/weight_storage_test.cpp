#include "model/weight_storage.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <map>
#include <string>

#include "model/safetensors.h"
#include "model/weights.h"
#include "tests/test_paths.h"

namespace tistsl::model {
namespace {

namespace nn = torch::nn;

struct ConvNetImpl : nn::Module {
  ConvNetImpl() {
    conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(3, 16, 3).padding(1)));
    norm = register_module("norm", nn::BatchNorm2d(16));
    conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(16, 8, 3).padding(1)));
  }
  torch::Tensor forward(const torch::Tensor& x) { return conv2(torch::relu(norm(conv1(x)))); }
  nn::Conv2d conv1{nullptr}, conv2{nullptr};
  nn::BatchNorm2d norm{nullptr};
};
TORCH_MODULE(ConvNet);

TEST(WeightStorage, Int8KeepsEachWeightWithinHalfItsChannelScale) {
  torch::manual_seed(3);
  const torch::Tensor w = torch::randn({6, 5, 3, 3}) * torch::arange(1, 7).reshape({6, 1, 1, 1});
  const auto file = encode_weights({{"w", w}}, WeightStorage::kInt8);
  ASSERT_EQ(file.at("w").scalar_type(), torch::kInt8);
  const torch::Tensor scale = file.at(std::string("w") + kScaleSuffix);
  ASSERT_EQ(scale.sizes(), torch::IntArrayRef({6}));
  const torch::Tensor back = decode_weights(file, "test").at("w");
  const torch::Tensor error = (back - w).abs().reshape({6, -1}).amax(1);
  EXPECT_TRUE((error <= scale * 0.5 + 1e-7).all().item<bool>());
  // The channel's largest weight is exact up to rounding: the scale follows each channel.
  EXPECT_TRUE(torch::allclose(scale, w.abs().reshape({6, -1}).amax(1) / 127.0));
  EXPECT_GT((back - w).abs().max().item<float>(), 0.0F);  // int8 really is lossy
}

TEST(WeightStorage, SmallAndOneDimensionalTensorsStayFloat32) {
  const torch::Tensor bias = torch::randn({300});
  const torch::Tensor tiny = torch::randn({4, 4});
  const torch::Tensor counter = torch::tensor({7}, torch::kInt64);
  const auto file =
      encode_weights({{"b", bias}, {"t", tiny}, {"n", counter}}, WeightStorage::kInt8);
  EXPECT_EQ(file.size(), 3U);
  EXPECT_TRUE(torch::equal(file.at("b"), bias));
  EXPECT_TRUE(torch::equal(file.at("t"), tiny));
  EXPECT_EQ(file.at("n").scalar_type(), torch::kInt64);
}

TEST(WeightStorage, Float16HalvesTheBytes) {
  const torch::Tensor w = torch::randn({8, 8, 3, 3});
  const auto file = encode_weights({{"w", w}}, WeightStorage::kFloat16);
  EXPECT_EQ(file.at("w").scalar_type(), torch::kFloat16);
  EXPECT_TRUE(torch::allclose(file.at("w").to(torch::kFloat32), w, 1e-3, 1e-3));
}

TEST(WeightStorage, Int8FileLoadsIntoTheModelAndPredictsCloseToFloat32) {
  torch::manual_seed(5);
  ConvNet reference;
  reference->eval();
  const std::string dir = testing::scratch_dir("weight_storage_int8");
  const std::string f32 = dir + "/f32.safetensors";
  const std::string q8 = dir + "/q8.safetensors";
  save_weights(*reference, f32);
  convert_weight_file(f32, q8, WeightStorage::kInt8);
  EXPECT_EQ(read_safetensors(q8).metadata.at("weight_storage"), "int8");
  EXPECT_LT(std::filesystem::file_size(q8), std::filesystem::file_size(f32) / 2);

  ConvNet loaded;
  loaded->eval();
  load_weights(*loaded, q8);
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, 3, 16, 16});
  const torch::Tensor a = reference->forward(x);
  const torch::Tensor b = loaded->forward(x);
  const double relative = ((a - b).norm() / a.norm()).item<double>();
  EXPECT_LT(relative, 0.02);
  EXPECT_GT(relative, 0.0);
}

TEST(WeightStorage, DecodeRejectsScalesThatDoNotFit) {
  const std::string scale_key = std::string("w") + kScaleSuffix;
  const torch::Tensor q = torch::zeros({4, 300}, torch::kInt8);
  EXPECT_THROW(
      {
        try {
          decode_weights({{scale_key, torch::ones({4})}}, "f.safetensors");
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("weights 'f.safetensors': 'w::scale' has no tensor"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      std::runtime_error);
  EXPECT_THROW(decode_weights({{"w", q}, {scale_key, torch::ones({3})}}, "f"), std::runtime_error);
  EXPECT_THROW(decode_weights({{"w", q.to(torch::kFloat32)}, {scale_key, torch::ones({4})}}, "f"),
               std::runtime_error);
  EXPECT_NO_THROW(decode_weights({{"w", q}, {scale_key, torch::ones({4})}}, "f"));
}

TEST(WeightStorage, ParsesItsNames) {
  EXPECT_EQ(parse_weight_storage("int8"), WeightStorage::kInt8);
  EXPECT_EQ(weight_storage_name(parse_weight_storage("f16")), "f16");
  EXPECT_THROW(parse_weight_storage("q4"), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::model
