// Test main for the LibTorch-free data library: reseeds the C and OpenCV random generators before
// every test, so a test's random data does not depend on which tests ran before it.
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cstdlib>

#include "tests/test_paths.h"

namespace {

class Reseed : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override {
    std::srand(0);
    cv::theRNG().state = 0x12345678;
  }
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new Reseed);
  tistsl::testing::install_scratch_cleanup();
  return RUN_ALL_TESTS();
}
