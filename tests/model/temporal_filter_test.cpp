// TisOptions::temporal_filter: in FVP and BVP each output disparity is blended per pixel with the
// neighbour frame's filtered output, by a weight that falls with their difference
// (data/weights/README.md, "Fifth pilot"). Checked against the formula, written out here.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "model/tis_stereo.h"
#include "tests/model/two_frames.h"

namespace tistsl::model {
namespace {

constexpr int64_t kIters = 2;

using testing::max_diff;
using testing::random_image;

TisStereo network_with(double weight, double sigma_px = 1.0) {
  return testing::seeded_small_network([&](TisOptions& o) {
    o.temporal_filter = weight;
    o.temporal_filter_px = sigma_px;
  });
}

class TemporalFilter : public testing::TwoFrames {
 protected:
  FramePrediction frame_a(TisStereo& network) {
    return network->forward_frame(left_a_, right_a_, nullptr, kIters);
  }
  FramePrediction frame_b(TisStereo& network, const TemporalState& neighbour) {
    return network->forward_frame(left_b_, right_b_, &neighbour, kIters);
  }
};

TEST_F(TemporalFilter, StateCarriesTheFinalFullResolutionOutput) {
  TisStereo network = network_with(0.5);
  const FramePrediction a = frame_a(network);
  ASSERT_TRUE(a.state.output.defined());
  EXPECT_EQ(a.state.output.sizes(), (std::vector<int64_t>{1, 1, 64, 96}));
  EXPECT_FALSE(a.state.output.requires_grad());
  EXPECT_TRUE(torch::equal(a.state.output, a.prediction.final()));  // the first frame: unfiltered
  const FramePrediction b = frame_b(network, a.state);
  EXPECT_TRUE(torch::equal(b.state.output, b.prediction.final()));  // later ones: filtered
}

TEST_F(TemporalFilter, ZeroIsThePapersModel) {
  TisStereo network = network_with(0.0);
  FramePrediction a = frame_a(network);
  const torch::Tensor before = frame_b(network, a.state).prediction.final();
  a.state.output = a.state.output + 0.1;  // ignored at 0
  EXPECT_EQ(max_diff(frame_b(network, a.state).prediction.final(), before), 0.0);
}

TEST_F(TemporalFilter, BlendsByAWeightThatFallsWithTheDifference) {
  const double weight = 0.5, sigma = 2.0;
  TisStereo plain = network_with(0.0);
  TisStereo filtered = network_with(weight, sigma);
  const FramePrediction a = frame_a(plain);
  const torch::Tensor d = frame_b(plain, a.state).prediction.final();
  // The neighbour's output at d + offset, offsets from 0 to 12 px: the filter moves each pixel by
  // g * offset with g = w exp(-(offset / sigma)^2 / 2), i.e. by at most w sigma exp(-1/2).
  TemporalState neighbour = a.state;
  const torch::Tensor offset = torch::linspace(0, 12, d.numel()).reshape(d.sizes());
  neighbour.output = d + offset;
  const torch::Tensor out = frame_b(filtered, neighbour).prediction.final();
  const torch::Tensor expected = d + weight * torch::exp(-0.5 * (offset / sigma).square()) * offset;
  EXPECT_LT(max_diff(out, expected), 1e-4);
  EXPECT_LT((out - d).abs().max().item<double>(), weight * sigma * std::exp(-0.5) + 1e-4);
  // Where the two agree exactly, and where they differ by 6 sigma, the output is the frame's own.
  EXPECT_LT(max_diff(out.flatten()[0], d.flatten()[0]), 1e-5);
  EXPECT_LT(max_diff(out.flatten()[-1], d.flatten()[-1]), 1e-4);
}

TEST_F(TemporalFilter, DoesNotFeedBackIntoTheIterations) {
  TisStereo plain = network_with(0.0);
  TisStereo filtered = network_with(1.0, 5.0);
  const FramePrediction a = frame_a(plain);
  const FramePrediction b_plain = frame_b(plain, a.state);
  const FramePrediction b_filtered = frame_b(filtered, a.state);
  EXPECT_GT(max_diff(b_plain.prediction.final(), b_filtered.prediction.final()), 1e-3);
  EXPECT_TRUE(torch::equal(b_plain.state.disparity, b_filtered.state.disparity));
  for (size_t itr = 0; itr < b_plain.state.hidden.size(); ++itr) {
    for (size_t k = 0; k < b_plain.state.hidden[itr].size(); ++k) {
      EXPECT_TRUE(torch::equal(b_plain.state.hidden[itr][k], b_filtered.state.hidden[itr][k]));
    }
  }
}

TEST_F(TemporalFilter, FiltersEveryTrainingIterationAndNotTheInitialDisparity) {
  TisStereo plain = network_with(0.0);
  TisStereo filtered = network_with(0.7, 3.0);
  const FramePrediction a = frame_a(plain);
  const Prediction p =
      plain->forward_frame(left_b_, right_b_, &a.state, kIters, Outputs::kTraining).prediction;
  const Prediction f =
      filtered->forward_frame(left_b_, right_b_, &a.state, kIters, Outputs::kTraining).prediction;
  ASSERT_EQ(f.iterations.size(), static_cast<size_t>(kIters));
  EXPECT_TRUE(torch::equal(p.init_disparity, f.init_disparity));
  for (int64_t itr = 0; itr < kIters; ++itr) {
    const torch::Tensor difference = a.state.output - p.iterations[itr];
    const torch::Tensor expected =
        p.iterations[itr] + 0.7 * torch::exp(-0.5 * (difference / 3.0).square()) * difference;
    EXPECT_LT(max_diff(f.iterations[itr], expected), 1e-4) << itr;
  }
}

TEST_F(TemporalFilter, BackwardIsStillForwardOnTheReversedClip) {
  TisStereo network = network_with(0.5, 2.0);
  const torch::Tensor left = torch::stack({left_a_, left_b_, random_image()});
  const torch::Tensor right = torch::stack({right_a_, right_b_, random_image()});
  const auto bvp = network->forward_clip(left, right, Mode::kBackward, kIters);
  const auto fvp = network->forward_clip(left.flip({0}), right.flip({0}), Mode::kForward, kIters);
  for (int64_t t = 0; t < 3; ++t) EXPECT_LT(max_diff(bvp[t].final(), fvp[2 - t].final()), 1e-5);
}

TEST_F(TemporalFilter, ALoadedNetworkCanRunAnotherFilter) {
  TisStereo plain = network_with(0.0);
  TisStereo changed = network_with(0.0);
  changed->set_temporal_filter(0.5, 2.0);
  TisStereo filtered = network_with(0.5, 2.0);
  const FramePrediction a = frame_a(plain);
  EXPECT_TRUE(torch::equal(frame_b(changed, a.state).prediction.final(),
                           frame_b(filtered, a.state).prediction.final()));
  EXPECT_THROW(changed->set_temporal_filter(1.5, 2.0), std::invalid_argument);
  EXPECT_EQ(changed->options().temporal_filter, 0.5);  // a rejected value changes nothing
}

TEST(TemporalFilterOptions, BadValuesAreRejected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double bad : {-0.1, 1.5, nan}) {
    TisOptions options = TisOptions::small();
    options.temporal_filter = bad;
    try {
      options.validate();
      FAIL() << "accepted temporal_filter " << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("temporal_filter must be in [0, 1]"),
                std::string::npos)
          << error.what();
    }
  }
  for (const double bad : {0.0, -1.0, inf, nan}) {
    TisOptions options = TisOptions::small();
    options.temporal_filter_px = bad;
    try {
      options.validate();
      FAIL() << "accepted temporal_filter_px " << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("temporal_filter_px must be a positive number"),
                std::string::npos)
          << error.what();
    }
  }
}

}  // namespace
}  // namespace tistsl::model
