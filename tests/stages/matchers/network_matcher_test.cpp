#include "stages/matchers/network_matcher.h"

#include <gtest/gtest.h>

#include "stages/matchers/network_matcher_model.h"
#include "stages/network/image_tensor.h"

namespace tistsl::stages {
namespace {

StereoFrame random_frame(int rows, int cols, std::size_t index) {
  StereoFrame f;
  f.index = index;
  f.name = "f" + std::to_string(index);
  f.left = cv::Mat(rows, cols, CV_8UC3);
  f.right = cv::Mat(rows, cols, CV_8UC3);
  cv::randu(f.left, 0, 256);
  cv::randu(f.right, 0, 256);
  return f;
}

model::TisStereo perturbed_small_model() {
  model::TisStereo network(model::TisOptions::small());
  torch::NoGradGuard no_grad;
  for (auto& item : network->named_parameters()) {
    if (item.key().rfind("fusion.", 0) == 0)
      item.value().add_(torch::randn_like(item.value()) * 0.05);
  }
  return network;
}

double max_diff(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

TEST(NetworkMatcher, ResetStartsANewStream) {
  NetworkMatcherOptions options;
  options.iters = 1;
  auto streaming = create_network_matcher(perturbed_small_model(), options);
  EXPECT_TRUE(streaming->temporal());
  EXPECT_EQ(streaming->concurrency(), Concurrency::kSerial);
  const StereoFrame a = random_frame(32, 64, 0), b = random_frame(32, 64, 1);
  streaming->begin(SequenceInfo{});
  streaming->process(a);
  const cv::Mat fused = streaming->process(b);
  streaming->reset();
  const cv::Mat fresh = streaming->process(b);
  EXPECT_GT(max_diff(fused, fresh), 1e-3);  // b fused with a's state differs from b alone
  streaming->reset();
  EXPECT_LE(max_diff(streaming->process(b), fresh), 1e-5);
}

TEST(NetworkMatcher, PadsOddSizesAndCropsBack) {
  NetworkMatcherOptions options;
  options.random_weights = true;
  options.preset = "small";
  options.iters = 1;
  options.temporal = false;
  auto matcher = create_network_matcher(options);
  EXPECT_NE(matcher->summary().find("random weights"), std::string::npos);
  const cv::Mat disparity = matcher->process(random_frame(20, 45, 0));
  EXPECT_EQ(disparity.type(), CV_32FC1);
  EXPECT_EQ(disparity.size(), cv::Size(45, 20));
}

// One rule for the mode's names, wherever text enters (flags, stage options, protocol configs).
TEST(InferenceMode, NamesEachModeAndStatesTheRuleOnce) {
  for (InferenceMode mode : kInferenceModes) {
    EXPECT_EQ(parse_inference_mode(inference_mode_name(mode), "--mode"), mode);
  }
  EXPECT_EQ(inference_mode_rule(), "must be ip, fvp or bidirectional");
  EXPECT_EQ(inference_mode_rule({InferenceMode::kImage, InferenceMode::kForward}),
            "must be ip or fvp");
  EXPECT_EQ(find_inference_mode("bidirectional", {InferenceMode::kImage}), std::nullopt);
  try {
    parse_inference_mode("sideways", "stage option 'mode'");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "stage option 'mode' must be ip, fvp or bidirectional, got 'sideways'");
  }
}

TEST(NetworkMatcher, ReadsItsOptionsByKey) {
  const NetworkMatcherOptions o = network_matcher_options_from(
      {{"iters", "4"}, {"mode", "ip"}, {"precision", "bf16"}, {"weights", "w.safetensors"}});
  EXPECT_EQ(o.iters, 4);
  EXPECT_FALSE(o.temporal);
  EXPECT_EQ(o.precision, Precision::kBFloat16);
  EXPECT_EQ(network_matcher_options_from({{"precision", "auto"}}).precision, std::nullopt);
  EXPECT_EQ(o.weights, "w.safetensors");
  EXPECT_TRUE(network_matcher_options_from({{"mode", "bidirectional"}}).temporal);
  EXPECT_THROW(network_matcher_options_from({{"mode", "sideways"}}), std::invalid_argument);
  EXPECT_THROW(network_matcher_options_from({{"precision", "fp8"}}), std::invalid_argument);
}

TEST(NetworkMatcher, RejectsMissingWeightsAndBadOptions) {
  EXPECT_THROW(create_network_matcher(NetworkMatcherOptions{}), std::invalid_argument);
  NetworkMatcherOptions o;
  o.random_weights = true;
  o.preset = "small";
  o.iters = 0;
  EXPECT_THROW(create_network_matcher(o), std::invalid_argument);
  o.iters = 1;
  EXPECT_THROW(network_matcher_options_from(StageOptions{{"device", "tpu"}}),
               std::invalid_argument);
  o.weights = "/nonexistent.safetensors";
  o.random_weights = false;
  o.preset = "";
  EXPECT_THROW(create_network_matcher(o), std::runtime_error);
}

}  // namespace
}  // namespace tistsl::stages
