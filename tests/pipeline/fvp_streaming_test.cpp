// The network matcher streaming through the real graphs gives the model's clip forward: FVP
// online, FVP and BVP in the bidirectional graph. Small random-weight model, fusion moved off
// its identity initialisation so that the temporal state changes the result.
#include <gtest/gtest.h>

#include "pipeline/inference_graph.h"
#include "stages/matchers/network_matcher_model.h"
#include "stages/network/image_tensor.h"
#include "tests/pipeline/graph_test_stages.h"

namespace tistsl::pipeline {
namespace {

constexpr int64_t kIters = 1;  // fusion acts at every iteration, the first included
constexpr std::size_t kFrames = 3;

// Random 32x64 frames (multiples of 32: the matcher pads nothing, forward_clip needs none).
class RandomSequence : public stages::StereoSequence {
 public:
  RandomSequence() {
    for (std::size_t i = 0; i < kFrames; ++i) {
      stages::StereoFrame f;
      f.index = i;
      f.name = "random" + std::to_string(i);
      f.left = cv::Mat(32, 64, CV_8UC3);
      f.right = cv::Mat(32, 64, CV_8UC3);
      cv::randu(f.left, 0, 256);
      cv::randu(f.right, 0, 256);
      frames_.push_back(f);
    }
  }
  const std::string& name() const override { return name_; }
  std::size_t size() const override { return frames_.size(); }
  cv::Size image_size() const override { return {64, 32}; }
  stages::StereoFrame read(std::size_t i) override { return frames_.at(i); }
  std::optional<stages::StereoGeometry> geometry() const override { return std::nullopt; }
  // [T,1,3,H,W] RGB 0..255 of one view.
  torch::Tensor clip(bool left) const {
    std::vector<torch::Tensor> views;
    for (const auto& f : frames_) views.push_back(stages::image_to_tensor(left ? f.left : f.right));
    return torch::stack(views);
  }

 private:
  std::string name_ = "random";
  std::vector<stages::StereoFrame> frames_;
};

class FvpStreaming : public ::testing::Test {
 protected:
  void SetUp() override {
    network_ = model::TisStereo(model::TisOptions::small());
    network_->eval();
    torch::NoGradGuard no_grad;
    for (auto& item : network_->named_parameters()) {
      if (item.key().rfind("fusion.", 0) == 0)
        item.value().add_(torch::randn_like(item.value()) * 0.05);
    }
  }

  // A stage around the test model, or around a copy of it (one model per graph branch).
  std::unique_ptr<stages::MatcherStage> matcher(bool temporal, bool copy = false) {
    stages::NetworkMatcherOptions options;
    options.iters = kIters;
    options.temporal = temporal;
    return stages::create_network_matcher(copy ? copy_of_network() : network_, options, "test");
  }

  model::TisStereo copy_of_network() {
    model::TisStereo copy(model::TisOptions::small());
    torch::NoGradGuard no_grad;
    const auto params = network_->named_parameters(), buffers = network_->named_buffers();
    for (auto& item : copy->named_parameters()) item.value().copy_(params[item.key()]);
    for (auto& item : copy->named_buffers()) item.value().copy_(buffers[item.key()]);
    return copy;
  }

  std::vector<torch::Tensor> clip_forward(model::Mode mode) {
    c10::InferenceMode inference;
    std::vector<torch::Tensor> out;
    for (const auto& p :
         network_->forward_clip(source_.clip(true), source_.clip(false), mode, kIters)) {
      out.push_back(p.final().clone());
    }
    return out;
  }

  InferenceStages stages_with_sink(testing::RecordingSink** sink) {
    InferenceStages stages;
    auto s = std::make_unique<testing::RecordingSink>(flight_);
    *sink = s.get();
    stages.sinks.push_back({"recording", std::move(s)});
    return stages;
  }

  static double max_diff(const cv::Mat& disparity, const torch::Tensor& expected) {
    return (stages::mat_to_disparity(disparity) - expected).abs().max().item<double>();
  }

  model::TisStereo network_{nullptr};
  RandomSequence source_;
  testing::InFlight flight_;
};

TEST_F(FvpStreaming, OnlineGraphEqualsTheClipForward) {
  testing::RecordingSink* sink = nullptr;
  InferenceStages stages = stages_with_sink(&sink);
  stages.matcher = {"tis", matcher(/*temporal=*/true)};
  run_online(source_, stages, GraphOptions{});
  const std::vector<torch::Tensor> fvp = clip_forward(model::Mode::kForward);
  const std::vector<torch::Tensor> ip = clip_forward(model::Mode::kImage);
  ASSERT_EQ(sink->results.size(), kFrames);
  for (std::size_t t = 0; t < kFrames; ++t) {
    EXPECT_LE(max_diff(sink->results[t].disparity, fvp[t]), 1e-5) << "frame " << t;
  }
  // The fused frames really differ from image prediction, so a stage that lost its state fails.
  EXPECT_GT(max_diff(sink->results[2].disparity, ip[2]), 1e-3);
}

TEST_F(FvpStreaming, ImageModeEqualsTheImagePrediction) {
  testing::RecordingSink* sink = nullptr;
  InferenceStages stages = stages_with_sink(&sink);
  stages.matcher = {"tis", matcher(/*temporal=*/false)};
  run_online(source_, stages, GraphOptions{});
  const std::vector<torch::Tensor> ip = clip_forward(model::Mode::kImage);
  for (std::size_t t = 0; t < kFrames; ++t) {
    EXPECT_LE(max_diff(sink->results[t].disparity, ip[t]), 1e-5) << "frame " << t;
  }
}

TEST_F(FvpStreaming, BidirectionalGraphEqualsForwardAndBackwardClips) {
  testing::RecordingSink* sink = nullptr;
  InferenceStages stages = stages_with_sink(&sink);
  stages.matcher = {"tis", matcher(true)};
  stages.backward_matcher = {"tis", matcher(true, /*copy=*/true)};
  GraphOptions options;
  options.window = kFrames;
  options.max_in_flight = kFrames;
  // tau = 0 and a steep eps make W sensitive to differences of 1e-3 px between the branches.
  options.st_cfm = {300.0, 0.0};
  run_bidirectional(source_, stages, options);
  const std::vector<torch::Tensor> fvp = clip_forward(model::Mode::kForward);
  const std::vector<torch::Tensor> bvp = clip_forward(model::Mode::kBackward);
  ASSERT_EQ(sink->results.size(), kFrames);
  for (std::size_t t = 0; t < kFrames; ++t) {
    EXPECT_LE(max_diff(sink->results[t].disparity, fvp[t]), 1e-5) << "frame " << t;
    const cv::Mat expected = stages::st_cfm_confidence(
        stages::disparity_to_mat(fvp[t]), stages::disparity_to_mat(bvp[t]), options.st_cfm);
    EXPECT_LE(cv::norm(sink->results[t].confidence, expected, cv::NORM_INF), 2e-3) << t;
    // Where the branches disagree W falls below the 0.5 that equal branches would give.
    EXPECT_LT(cv::mean(expected)[0], 0.45) << "frame " << t;
  }
}

}  // namespace
}  // namespace tistsl::pipeline
