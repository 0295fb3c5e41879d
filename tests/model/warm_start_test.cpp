// TisOptions::warm_start: in FVP and BVP a frame starts its iterations from a blend of its own
// initial disparity and the neighbour's final one (data/weights/README.md, "Fourth pilot").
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

TisStereo network_with(double warm_start) {
  return testing::seeded_small_network([&](TisOptions& o) { o.warm_start = warm_start; });
}

class WarmStart : public testing::TwoFrames {
 protected:
  // Frame B after `neighbour` (the fusion is at identity, so only the warm start can differ).
  torch::Tensor frame_b(TisStereo& network, const TemporalState& neighbour) {
    return network->forward_frame(left_b_, right_b_, &neighbour, kIters).prediction.final();
  }

  torch::Tensor own_init_disparity(TisStereo& network) {
    return network->encode(left_b_, right_b_, Outputs::kInference).init_disp;
  }
};

TEST_F(WarmStart, StateCarriesTheFinalQuarterResolutionDisparity) {
  TisStereo network = network_with(0.0);
  const FramePrediction a = network->forward_frame(left_a_, right_a_, nullptr, kIters);
  ASSERT_TRUE(a.state.disparity.defined());
  EXPECT_EQ(a.state.disparity.sizes(), (std::vector<int64_t>{1, 1, 16, 24}));
  EXPECT_FALSE(a.state.disparity.requires_grad());
}

TEST_F(WarmStart, ZeroIsThePapersModel) {
  TisStereo network = network_with(0.0);
  FramePrediction a = network->forward_frame(left_a_, right_a_, nullptr, kIters);
  const torch::Tensor ip = network->forward(left_b_, right_b_, kIters).final();
  a.state.disparity = a.state.disparity + 10.0;  // ignored at 0
  EXPECT_EQ(max_diff(frame_b(network, a.state), ip), 0.0);
}

TEST_F(WarmStart, OneStartsFromTheNeighboursDisparity) {
  TisStereo network = network_with(1.0);
  FramePrediction a = network->forward_frame(left_a_, right_a_, nullptr, kIters);
  const torch::Tensor ip = network->forward(left_b_, right_b_, kIters).final();
  EXPECT_GT(max_diff(frame_b(network, a.state), ip), 1e-3);
  // Handing frame B its own initial disparity as the neighbour's gives back its IP output.
  a.state.disparity = own_init_disparity(network);
  EXPECT_LT(max_diff(frame_b(network, a.state), ip), 1e-4);
}

TEST_F(WarmStart, BlendsTheTwoStarts) {
  // w = 0.25 with the neighbour at init + 4 d starts where w = 1 with it at init + d does.
  TisStereo quarter = network_with(0.25);
  TisStereo one = network_with(1.0);
  const torch::Tensor init = own_init_disparity(quarter);
  const torch::Tensor offset = torch::rand_like(init) * 2.0;
  TemporalState far, near;
  far = quarter->forward_frame(left_a_, right_a_, nullptr, kIters).state;
  near = far;
  far.disparity = init + 4.0 * offset;
  near.disparity = init + offset;
  EXPECT_LT(max_diff(frame_b(quarter, far), frame_b(one, near)), 1e-4);
}

TEST_F(WarmStart, BackwardIsStillForwardOnTheReversedClip) {
  TisStereo network = network_with(0.5);
  const torch::Tensor left = torch::stack({left_a_, left_b_, random_image()});
  const torch::Tensor right = torch::stack({right_a_, right_b_, random_image()});
  const auto bvp = network->forward_clip(left, right, Mode::kBackward, kIters);
  const auto fvp = network->forward_clip(left.flip({0}), right.flip({0}), Mode::kForward, kIters);
  for (int64_t t = 0; t < 3; ++t) EXPECT_LT(max_diff(bvp[t].final(), fvp[2 - t].final()), 1e-5);
}

TEST(WarmStartOptions, OutsideZeroToOneIsRejected) {
  for (const double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    TisOptions options = TisOptions::small();
    options.warm_start = bad;
    try {
      options.validate();
      FAIL() << "accepted warm_start " << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("warm_start must be in [0, 1]"), std::string::npos)
          << error.what();
    }
  }
}

}  // namespace
}  // namespace tistsl::model
