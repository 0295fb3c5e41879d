#include "stages/network/precision.h"

#include <gtest/gtest.h>

#include <iostream>

#include "model/safetensors.h"
#include "model/tis_stereo.h"
#include "model/weights.h"
#include "stages/io/image_file.h"
#include "stages/matchers/network_matcher.h"
#include "stages/network/device_choice.h"
#include "stages/network/network_loading.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

TEST(Precision, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(parse_precision("fp32"), Precision::kFloat32);
  EXPECT_EQ(parse_precision("bf16"), Precision::kBFloat16);
  EXPECT_THROW(parse_precision("fp16"), std::invalid_argument);
  EXPECT_EQ(precision_name(Precision::kFloat32), "fp32");
  EXPECT_EQ(precision_name(Precision::kBFloat16), "bf16");
  EXPECT_EQ(parse_precision_choice("auto"), std::nullopt);
  EXPECT_EQ(parse_precision_choice("bf16"), Precision::kBFloat16);
  EXPECT_EQ(precision_choice_name(std::nullopt), "auto");
  EXPECT_EQ(precision_choice_name(Precision::kFloat32), "fp32");
}

// auto follows the hardware: bf16 on a GPU, on this CPU only with native bf16 instructions.
TEST(DeviceChoice, ParsesNamesOnceAndRejectsOthersWithOneRule) {
  for (const std::string name : {"cpu", "cuda", "cuda:0", "cuda:12", "cuda:127"}) {
    EXPECT_EQ(device_choice_name(parse_device_choice(name)), name);
  }
  EXPECT_FALSE(parse_device_choice("cpu").gpu());
  EXPECT_EQ(parse_device_choice("cuda:3").index, 3);
  EXPECT_EQ(parse_device_choice("cuda").index, -1);
  for (const std::string bad :
       {"tpu", "", "CPU", "cuda:", "cuda:x", "cuda:-1", "cuda:1a", "cuda:128", "cuda:0001"}) {
    try {
      parse_device_choice(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "--device must be cpu, cuda or cuda:N, got '" + bad + "'");
    }
  }
  EXPECT_EQ(torch_device(DeviceChoice{}), torch::Device(torch::kCPU));
  if (!torch::cuda::is_available()) {
    EXPECT_THROW(torch_device(parse_device_choice("cuda")), std::invalid_argument);
  }
}

TEST(Precision, AutoIsBf16WhereTheDeviceHasItNatively) {
  EXPECT_EQ(parse_precision("auto", torch::kCPU),
            native_bf16(torch::kCPU) ? Precision::kBFloat16 : Precision::kFloat32);
  EXPECT_EQ(parse_precision("auto", torch::Device(torch::kCUDA)), Precision::kBFloat16);
  EXPECT_TRUE(native_bf16(torch::Device(torch::kCUDA)));
  try {
    parse_precision("fp16");
    FAIL() << "fp16 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--precision must be fp32, bf16 or auto, got 'fp16'");
  }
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

// The same bar on what `tistsl infer` runs by default: the embedded checkpoint streaming the
// embedded sample in FVP at 12 iterations, bf16 against fp32, over its first four frames.
TEST(Precision, Bf16DisparityStaysCloseToFp32OnTheEmbeddedSample) {
  const std::string root = tistsl::testing::source_dir() + "/data/";
  NetworkMatcherOptions options;
  options.weights = root + "weights/tistsl_small_synthetic_int8.safetensors";
  auto fp32 = create_network_matcher(options);
  options.precision = Precision::kBFloat16;
  auto bf16 = create_network_matcher(options);
  double sum = 0.0;
  const int frames = 4;
  for (int i = 0; i < frames; ++i) {
    StereoFrame frame;
    frame.index = static_cast<std::size_t>(i);
    frame.name = "frame_00000" + std::to_string(i);
    frame.left = read_bgr_image(root + "sample_video/left/" + frame.name + ".png");
    frame.right = read_bgr_image(root + "sample_video/right/" + frame.name + ".png");
    const cv::Mat a = fp32->process(frame), b = bf16->process(frame);
    const double mean = cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total());
    EXPECT_LT(mean, 0.1) << frame.name;
    sum += mean;
  }
  RecordProperty("sample_bf16_mean_abs_px", std::to_string(sum / frames));
  std::cout << "embedded sample: bf16 against fp32, mean |diff| " << sum / frames << " px\n";
}

}  // namespace
}  // namespace tistsl::stages
