// `tistsl synth` end to end: the real binary writes a video directory.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "stages/synth/synthetic_video.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

const std::string kSmall = " --width 48 --height 32 --frames 2";

std::string bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(SynthCommand, WritesAVideoDirectory) {
  const fs::path out = fs::path(tistsl::testing::scratch_dir("synth_command_write")) / "video";
  const CommandResult run =
      run_tistsl("synth --out " + out.string() + kSmall + " --seed 4 --baseline 3.5 --motion 1");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("written to " + out.string()), std::string::npos) << run.output;
  EXPECT_TRUE(fs::exists(out / "left" / "frame_000001.png"));
  EXPECT_TRUE(fs::exists(out / "right" / "frame_000001.png"));
  EXPECT_TRUE(fs::exists(out / "disparity" / "frame_000001.pfm"));
  EXPECT_TRUE(fs::exists(out / "flow" / "frame_000000.flo"));
  EXPECT_FALSE(fs::exists(out / "flow" / "frame_000001.flo"));
  EXPECT_TRUE(fs::exists(out / "calibration.yaml"));
  const auto json = nlohmann::json::parse(bytes_of(out / "synth.json"));
  EXPECT_EQ(json.at("seed").get<int>(), 4);
  EXPECT_EQ(json.at("width_px").get<int>(), 48);
  EXPECT_EQ(json.at("baseline_mm").get<double>(), 3.5);
  EXPECT_EQ(json.at("camera_speed_mm_per_frame").get<double>(), 1.0);
}

TEST(SynthCommand, WritesWhatTheGeneratorRendersForTheSeed) {
  const fs::path root = tistsl::testing::scratch_dir("synth_command_seed");
  ASSERT_EQ(run_tistsl("synth --out " + (root / "a").string() + kSmall + " --seed 1").status, 0);
  ASSERT_EQ(run_tistsl("synth --out " + (root / "b").string() + kSmall + " --seed 2").status, 0);
  stages::SynthOptions options;
  options.width = 48;
  options.height = 32;
  options.frames = 2;
  options.seed = 1;
  const cv::Mat expected = stages::SyntheticVideo(options).render(1).right;
  const std::string image = "right/frame_000001.png";
  EXPECT_EQ(cv::norm(cv::imread((root / "a" / image).string()), expected, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(cv::imread((root / "b" / image).string()), expected, cv::NORM_L1), 0.0);
}

TEST(SynthCommand, RefusesANonEmptyDirectoryUnlessForced) {
  const fs::path out = tistsl::testing::scratch_dir("synth_command_force");
  std::ofstream(out / "notes.txt") << "keep";
  const CommandResult refused = run_tistsl("synth --out " + out.string() + kSmall);
  EXPECT_NE(refused.status, 0);
  EXPECT_EQ(refused.output, "error: synthetic video '" + out.string() +
                                "': directory exists and is not empty (use --force to replace "
                                "it)\n");
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  const CommandResult forced = run_tistsl("synth --force --out " + out.string() + kSmall);
  ASSERT_EQ(forced.status, 0) << forced.output;
  EXPECT_FALSE(fs::exists(out / "notes.txt"));
  EXPECT_TRUE(fs::exists(out / "synth.json"));
}

TEST(SynthCommand, BadOptionIsOneLineNamingItAndWritesNothing) {
  const fs::path root = tistsl::testing::scratch_dir("synth_command_bad");
  const CommandResult run =
      run_tistsl("synth --out " + (root / "video").string() + kSmall + " --baseline -2");
  EXPECT_NE(run.status, 0);
  EXPECT_EQ(run.output,
            "error: synth option baseline_mm must be finite and in (0, min_depth_mm) mm, got -2\n");
  EXPECT_TRUE(fs::is_empty(root));
}

TEST(SynthCommand, DomainPresetSetsTheAppearanceAndExplicitFlagsOverrideIt) {
  const fs::path root = tistsl::testing::scratch_dir("synth_command_domain");
  const CommandResult run = run_tistsl("synth --out " + (root / "target").string() + kSmall +
                                       " --domain target --noise 0.5 --label-first");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("target domain"), std::string::npos) << run.output;
  const auto json = nlohmann::json::parse(bytes_of(root / "target" / "synth.json"));
  EXPECT_EQ(json.at("palette"), "liver") << "from the preset";
  EXPECT_EQ(json.at("instruments"), 2) << "from the preset";
  EXPECT_DOUBLE_EQ(json.at("noise_sigma_grey").get<double>(), 0.5) << "the flag wins";
  EXPECT_EQ(json.at("frames"), 2) << "the flag wins";
  EXPECT_TRUE(fs::exists(root / "target" / "disparity" / "frame_000000.pfm"));
  EXPECT_FALSE(fs::exists(root / "target" / "disparity" / "frame_000001.pfm")) << "--label-first";
  EXPECT_FALSE(fs::exists(root / "target" / "flow"));
  EXPECT_TRUE(fs::exists(root / "target" / "instrument" / "frame_000001.png"));
  const CommandResult bad =
      run_tistsl("synth --out " + (root / "bad").string() + kSmall + " --domain mars");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--domain"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(root / "bad"));
}

}  // namespace
}  // namespace tistsl::tools
