// Two random stereo frames A and B and a small network seeded the same way for every option set:
// the fixture of the tests of FVP/BVP extensions (warm start, temporal filter), which compare a
// network with an option against the same weights without it.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "model/tis_stereo.h"

namespace tistsl::model::testing {

inline torch::Tensor random_image() { return torch::rand({1, 3, 64, 96}) * 255; }

inline double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

// The small preset with `options` applied; the same weights whatever `options` changes.
template <typename Change>
TisStereo seeded_small_network(Change change) {
  TisOptions options = TisOptions::small();
  change(options);
  torch::manual_seed(0);
  TisStereo network(options);
  network->eval();
  return network;
}

class TwoFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    left_a_ = random_image();
    right_a_ = random_image();
    left_b_ = random_image();
    right_b_ = random_image();
  }

  torch::NoGradGuard no_grad_;
  torch::Tensor left_a_, right_a_, left_b_, right_b_;
};

}  // namespace tistsl::model::testing
