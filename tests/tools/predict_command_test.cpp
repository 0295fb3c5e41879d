// `tistsl predict` end to end: the real binary, real images, real weight files.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "model/safetensors.h"
#include "stages/io/image_file.h"
#include "stages/io/pfm.h"
#include "stages/network/image_tensor.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

// Writes the fixture's [1,3,H,W] RGB tensor as a PNG (BGR on disk).
void write_tensor_png(const torch::Tensor& rgb, const std::string& path) {
  const torch::Tensor hwc =
      rgb[0].permute({1, 2, 0}).flip({2}).round().clamp(0, 255).to(torch::kU8).contiguous();
  const cv::Mat bgr(static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(1)), CV_8UC3,
                    hwc.data_ptr());
  ASSERT_TRUE(cv::imwrite(path, bgr));
}

TEST(PredictCommand, MatchesTheOfficialCodeOnTheParityCase) {
  TISTSL_REQUIRE_SHARED(shared);
  const std::string dir = shared + "/fixtures/igev_parity/";
  const auto fixture = model::read_safetensors(dir + "cones_64x128.safetensors").tensors;
  const std::string scratch = tistsl::testing::scratch_dir("predict_parity");
  write_tensor_png(fixture.at("input.left"), scratch + "/left.png");
  write_tensor_png(fixture.at("input.right"), scratch + "/right.png");
  // The fixture's inputs are integer-valued crops, so the PNG round trip is exact.
  ASSERT_TRUE(torch::equal(stages::image_to_tensor(stages::read_bgr_image(scratch + "/left.png")),
                           fixture.at("input.left")));
  const CommandResult run =
      run_tistsl("predict --weights " + dir + "weights.safetensors --left " + scratch +
                 "/left.png --right " + scratch + "/right.png --iters 4 --out " + scratch +
                 "/disp.pfm --png " + scratch + "/disp.png --threads 2");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("official IGEV-Stereo checkpoint"), std::string::npos) << run.output;
  const torch::Tensor disparity = stages::mat_to_disparity(stages::read_pfm(scratch + "/disp.pfm"));
  const double error = (disparity - fixture.at("test.iters4")).abs().max().item<double>();
  EXPECT_LE(error, 1e-3) << "max |diff| " << error << " px";
  EXPECT_EQ(cv::imread(scratch + "/disp.png").size(), cv::Size(128, 64));

  // --precision bf16 stays within the 0.1 px bar of the official fp32 output (mean |diff|).
  const CommandResult bf16 = run_tistsl(
      "predict --weights " + dir + "weights.safetensors --left " + scratch + "/left.png --right " +
      scratch + "/right.png --iters 4 --precision bf16 --out " + scratch + "/bf16.pfm --threads 2");
  ASSERT_EQ(bf16.status, 0) << bf16.output;
  EXPECT_NE(bf16.output.find("2 threads, bf16"), std::string::npos) << bf16.output;
  const torch::Tensor low = stages::mat_to_disparity(stages::read_pfm(scratch + "/bf16.pfm"));
  EXPECT_LT((low - fixture.at("test.iters4")).abs().mean().item<double>(), 0.1);
}

TEST(PredictCommand, PadsOddSizesAndCropsBack) {
  TISTSL_REQUIRE_SHARED(shared);
  const std::string scene = shared + "/data/middlebury_2003/venus/";
  const std::string out = tistsl::testing::scratch_dir("predict_venus") + "/venus.pfm";
  const CommandResult run =
      run_tistsl("predict --random-weights --preset small --left " + scene + "im2.png --right " +
                 scene + "im6.png --iters 1 --out " + out);
  ASSERT_EQ(run.status, 0) << run.output;
  const cv::Mat disparity = stages::read_pfm(out);
  EXPECT_EQ(disparity.size(), cv::Size(434, 383));
  EXPECT_TRUE(cv::checkRange(disparity));
}

TEST(PredictCommand, BadInputsGiveOneErrorLineAndNoOutput) {
  const std::string scratch = tistsl::testing::scratch_dir("predict_errors");
  const std::string out = scratch + "/never.pfm";
  const CommandResult missing =
      run_tistsl("predict --random-weights --left " + scratch + "/nope.png --right " + scratch +
                 "/nope.png --out " + out);
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.output.find("error: image '" + scratch + "/nope.png': cannot open file"),
            std::string::npos)
      << missing.output;
  EXPECT_FALSE(std::filesystem::exists(out));

  const std::string corrupt = scratch + "/corrupt.safetensors";
  std::ofstream(corrupt) << "not a weights file";
  const CommandResult bad_weights =
      run_tistsl("predict --weights " + corrupt + " --left a.png --right b.png --out " + out);
  EXPECT_NE(bad_weights.status, 0);
  EXPECT_NE(bad_weights.output.find("error: "), std::string::npos) << bad_weights.output;
  EXPECT_NE(bad_weights.output.find(corrupt), std::string::npos) << bad_weights.output;

  const CommandResult bad_mode =
      run_tistsl("predict --random-weights --mode fvp --left a --right b --out " + out);
  EXPECT_NE(bad_mode.status, 0);
  EXPECT_NE(bad_mode.output.find("--mode must be ip"), std::string::npos) << bad_mode.output;
  EXPECT_FALSE(std::filesystem::exists(out));

  const CommandResult bad_precision =
      run_tistsl("predict --random-weights --precision fp16 --left a --right b --out " + out);
  EXPECT_NE(bad_precision.status, 0);
  EXPECT_NE(bad_precision.output.find("--precision must be fp32, bf16 or auto, got 'fp16'"),
            std::string::npos)
      << bad_precision.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace tistsl::tools
