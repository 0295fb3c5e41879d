// Shared test main: reseeds every random generator before each test, so a test's random data
// does not depend on which tests ran before it.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>

#include "tests/test_paths.h"

namespace {

class Reseed : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override {
    torch::manual_seed(0);
    std::srand(0);
  }
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  torch::set_num_threads(2);
  ::testing::UnitTest::GetInstance()->listeners().Append(new Reseed);
  tistsl::testing::install_scratch_cleanup();
  return RUN_ALL_TESTS();
}
