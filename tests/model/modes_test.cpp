// The algebra of the three modes (ARCHITECTURE.md section 3), on random weights with the temporal
// fusion moved away from its identity initialisation.
#include <gtest/gtest.h>

#include <vector>

#include "model/fusion_kernels.h"
#include "model/tis_stereo.h"

namespace tistsl::model {
namespace {

constexpr int64_t kIters = 2;
constexpr double kTolerance = 1e-5;

// A clip [T,1,3,64,96] of random images in 0..255.
torch::Tensor random_clip(int64_t frames) { return torch::rand({frames, 1, 3, 64, 96}) * 255; }

torch::Tensor reversed(const torch::Tensor& clip) { return clip.flip({0}); }

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

class Modes : public ::testing::Test {
 protected:
  void SetUp() override {
    network_ = TisStereo(TisOptions::small());
    network_->eval();
    perturb_fusion();
    left_ = random_clip(3);
    right_ = random_clip(3);
  }

  // Moves every fusion module away from identity so that fusion changes the result.
  void perturb_fusion() {
    torch::NoGradGuard no_grad;
    for (auto& item : network_->named_parameters()) {
      if (item.key().rfind("fusion.", 0) == 0)
        item.value().add_(torch::randn_like(item.value()) * 0.05);
    }
  }

  std::vector<Prediction> clip(Mode mode, const torch::Tensor& left, const torch::Tensor& right) {
    return network_->forward_clip(left, right, mode, kIters);
  }

  torch::NoGradGuard no_grad_;
  TisStereo network_{nullptr};
  torch::Tensor left_, right_;
};

TEST_F(Modes, FusionChangesLaterFrames) {
  const auto ip = clip(Mode::kImage, left_, right_);
  const auto fvp = clip(Mode::kForward, left_, right_);
  EXPECT_GT(max_diff(fvp[1].final(), ip[1].final()), 1e-3);
  EXPECT_GT(max_diff(fvp[2].final(), ip[2].final()), 1e-3);
}

TEST_F(Modes, ForwardFirstFrameIsImagePrediction) {
  const auto ip = clip(Mode::kImage, left_, right_);
  const auto fvp = clip(Mode::kForward, left_, right_);
  EXPECT_LE(max_diff(fvp[0].final(), ip[0].final()), kTolerance);
}

TEST_F(Modes, BackwardLastFrameIsImagePrediction) {
  const auto ip = clip(Mode::kImage, left_, right_);
  const auto bvp = clip(Mode::kBackward, left_, right_);
  EXPECT_LE(max_diff(bvp[2].final(), ip[2].final()), kTolerance);
}

TEST_F(Modes, BackwardIsForwardOnTheReversedClip) {
  const auto bvp = clip(Mode::kBackward, left_, right_);
  const auto fvp_reversed = clip(Mode::kForward, reversed(left_), reversed(right_));
  for (size_t t = 0; t < bvp.size(); ++t) {
    EXPECT_LE(max_diff(bvp[t].final(), fvp_reversed[bvp.size() - 1 - t].final()), kTolerance)
        << "frame " << t;
  }
}

TEST_F(Modes, ForwardIsCausal) {
  const auto fvp = clip(Mode::kForward, left_, right_);
  torch::Tensor left_changed = left_.clone();
  left_changed[2] = torch::rand_like(left_changed[2]) * 255;
  const auto fvp_changed = clip(Mode::kForward, left_changed, right_);
  EXPECT_LE(max_diff(fvp[0].final(), fvp_changed[0].final()), kTolerance);
  EXPECT_LE(max_diff(fvp[1].final(), fvp_changed[1].final()), kTolerance);
  EXPECT_GT(max_diff(fvp[2].final(), fvp_changed[2].final()), 1e-3);
}

TEST_F(Modes, IdentityInitialisationGivesImagePredictionInEveryMode) {
  network_->reset_fusion_to_identity();
  const auto ip = clip(Mode::kImage, left_, right_);
  const auto fvp = clip(Mode::kForward, left_, right_);
  const auto bvp = clip(Mode::kBackward, left_, right_);
  for (size_t t = 0; t < ip.size(); ++t) {
    EXPECT_LE(max_diff(fvp[t].final(), ip[t].final()), kTolerance) << "FVP frame " << t;
    EXPECT_LE(max_diff(bvp[t].final(), ip[t].final()), kTolerance) << "BVP frame " << t;
  }
}

TEST_F(Modes, StreamingFrameByFrameEqualsClipForward) {
  const auto fvp = clip(Mode::kForward, left_, right_);
  TemporalState state;
  for (int64_t t = 0; t < left_.size(0); ++t) {
    FramePrediction frame =
        network_->forward_frame(left_[t], right_[t], t == 0 ? nullptr : &state, kIters);
    EXPECT_LE(max_diff(frame.prediction.final(), fvp[t].final()), 1e-6) << "frame " << t;
    ASSERT_EQ(frame.state.hidden.size(), static_cast<size_t>(kIters));
    state = std::move(frame.state);
  }
}

// The overload that takes the neighbour's state by rvalue drops each iteration's states once
// fused (a stream then holds about one frame's states, not two) and predicts the same frames;
// the one that takes a pointer leaves the caller's state whole.
TEST_F(Modes, AConsumedStateIsFreedAsItIsFusedAndGivesTheSameFrames) {
  TemporalState by_pointer, consumed;
  for (int64_t t = 0; t < left_.size(0); ++t) {
    FramePrediction a =
        network_->forward_frame(left_[t], right_[t], t == 0 ? nullptr : &by_pointer, kIters);
    FramePrediction b = network_->forward_frame(left_[t], right_[t], std::move(consumed), kIters);
    EXPECT_EQ(max_diff(a.prediction.final(), b.prediction.final()), 0.0) << "frame " << t;
    if (t > 0) {
      ASSERT_EQ(consumed.hidden.size(), static_cast<size_t>(kIters));
      for (const auto& level_states : consumed.hidden) EXPECT_TRUE(level_states.empty());
      EXPECT_TRUE(consumed.disparity.defined());
      for (const auto& level_states : by_pointer.hidden) EXPECT_EQ(level_states.size(), 3u);
    }
    by_pointer = std::move(a.state);
    consumed = std::move(b.state);
  }
}

// At inference a recorded state keeps each iteration's statistics of its states for the next
// frame's fusion (TemporalState::pooled); dropping them makes that frame pool the states again,
// with the same result.
TEST_F(Modes, KeptStatisticsGiveTheFramesOfPoolingTheStatesAgain) {
  TemporalState kept, dropped;
  for (int64_t t = 0; t < left_.size(0); ++t) {
    FramePrediction a = network_->forward_frame(left_[t], right_[t], std::move(kept), kIters);
    dropped.pooled.clear();
    FramePrediction b = network_->forward_frame(left_[t], right_[t], std::move(dropped), kIters);
    EXPECT_LE(max_diff(a.prediction.final(), b.prediction.final()), 1e-5) << "frame " << t;
    ASSERT_EQ(a.state.pooled.size(), static_cast<size_t>(kIters));
    for (int64_t i = 0; i < kIters; ++i) {
      ASSERT_EQ(a.state.pooled[i].size(), a.state.hidden[i].size());
      for (size_t k = 0; k < a.state.hidden[i].size(); ++k) {
        EXPECT_LT(max_diff(a.state.pooled[i][k], channel_statistics(a.state.hidden[i][k])), 1e-6)
            << "frame " << t << " iteration " << i << " level " << k;
      }
    }
    kept = std::move(a.state);
    dropped = std::move(b.state);
  }
}

// Training keeps no statistics: with gradients on, the fusion takes the concatenation.
TEST_F(Modes, AStateRecordedWithGradientsKeepsNoStatistics) {
  torch::AutoGradMode gradients(true);
  FramePrediction frame = network_->forward_frame(left_[0], right_[0], nullptr, kIters);
  ASSERT_EQ(frame.state.pooled.size(), static_cast<size_t>(kIters));
  for (const auto& iteration : frame.state.pooled) EXPECT_TRUE(iteration.empty());
}

TEST_F(Modes, TrainingOutputsHoldInitialAndEveryIteration) {
  const auto training =
      network_->forward_clip(left_, right_, Mode::kForward, 3, Outputs::kTraining);
  const auto inference = network_->forward_clip(left_, right_, Mode::kForward, 3);
  for (size_t t = 0; t < training.size(); ++t) {
    ASSERT_EQ(training[t].iterations.size(), 3u);
    ASSERT_TRUE(training[t].init_disparity.defined());
    EXPECT_EQ(training[t].init_disparity.sizes(), (std::vector<int64_t>{1, 1, 64, 96}));
    ASSERT_EQ(inference[t].iterations.size(), 1u);
    EXPECT_LE(max_diff(training[t].final(), inference[t].final()), kTolerance);
  }
}

TEST_F(Modes, NeighbourWithTooFewIterationsIsRejected) {
  FramePrediction first = network_->forward_frame(left_[0], right_[0], nullptr, 1);
  EXPECT_THROW(network_->forward_frame(left_[1], right_[1], &first.state, 2), c10::Error);
}

TEST_F(Modes, BadInputShapesAreRejected) {
  const torch::Tensor odd = torch::rand({1, 3, 60, 96}) * 255;
  EXPECT_THROW(network_->forward(odd, odd, 1), c10::Error);
  EXPECT_THROW(network_->forward(left_[0], right_[0].narrow(3, 0, 64), 1), c10::Error);
  EXPECT_THROW(network_->forward_clip(left_[0], right_[0], Mode::kForward, 1), c10::Error);
}

}  // namespace
}  // namespace tistsl::model
