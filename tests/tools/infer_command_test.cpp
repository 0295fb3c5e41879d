// `tistsl infer` end to end: the real binary on small synthetic video directories.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "stages/io/pfm.h"
#include "stages/synth/synth_writer.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

// A synthetic video directory (left/ right/ disparity/ flow/ calibration.yaml), frames
// frame_000000, frame_000001, ...
std::string synthetic_directory(const std::string& name, int width, int height, int frames) {
  const std::string dir = tistsl::testing::scratch_dir(name) + "/video";
  stages::SynthOptions options;
  options.width = width;
  options.height = height;
  options.frames = frames;
  stages::write_synthetic_video(dir, options, /*force=*/false);
  return dir;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// Mean |estimate - truth| over pixels known in both, and the share of known truth estimated.
std::pair<double, double> epe_and_density(const cv::Mat& estimate, const cv::Mat& truth) {
  double sum = 0;
  int known = 0, both = 0;
  for (int y = 0; y < truth.rows; ++y) {
    for (int x = 0; x < truth.cols; ++x) {
      const float gt = truth.at<float>(y, x), d = estimate.at<float>(y, x);
      if (gt <= 0) continue;
      ++known;
      if (d <= 0) continue;
      ++both;
      sum += std::abs(d - gt);
    }
  }
  return {both ? sum / both : 1e9, known ? static_cast<double>(both) / known : 0.0};
}

TEST(InferCommand, SgbmWritesOutputsNamedAfterTheInputFrames) {
  const std::string video = synthetic_directory("infer_sgbm", 192, 144, 3);
  const std::string out = fs::path(video).parent_path().string() + "/run";
  const CommandResult run = run_tistsl("infer " + video + " --matcher sgbm --out " + out +
                                       " --ply --set sgbm.num_disparities=32 --threads 2");
  ASSERT_EQ(run.status, 0) << run.output;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "frame_00000" + std::to_string(i);
    for (const std::string& file : {"disparity/" + name + ".pfm", "depth/" + name + ".pfm",
                                    "vis/" + name + ".png", "pointcloud/" + name + ".ply"}) {
      EXPECT_TRUE(fs::is_regular_file(out + "/" + file)) << file;
    }
    const auto [epe, density] =
        epe_and_density(stages::read_pfm(out + "/disparity/" + name + ".pfm"),
                        stages::read_pfm(video + "/disparity/" + name + ".pfm"));
    std::cout << name << ": SGBM EPE " << epe << " px over " << 100 * density << "% of pixels\n";
    EXPECT_LT(epe, 1.0);
    EXPECT_GT(density, 0.6);
  }
  EXPECT_TRUE(fs::is_regular_file(out + "/vis/video.mp4"));
  EXPECT_FALSE(fs::exists(out + "/confidence"));  // online mode has no confidence
  const nlohmann::json report = read_json(out + "/run.json");
  EXPECT_EQ(report.at("matcher").at("name"), "sgbm");
  EXPECT_EQ(report.at("input").at("frames"),
            (nlohmann::json{"frame_000000", "frame_000001", "frame_000002"}));
  EXPECT_GT(report.at("calibration").at("focal_px").get<double>(), 0.0);
  EXPECT_EQ(report.at("timings").at("frames"), 3);
  EXPECT_FALSE(report.at("timings").at("stages").empty());
  EXPECT_EQ(report.at("graph").at("threads"), 2);
  // The frames carry ground truth: infer scores itself (CODD protocol, holes count as errors).
  const nlohmann::json& truth = report.at("ground_truth");
  EXPECT_EQ(truth.at("frames"), 3);
  EXPECT_LT(truth.at("epe_px").get<double>(), 3.0);
  EXPECT_GT(truth.at("estimated_pct").get<double>(), 60.0);
  EXPECT_NE(run.output.find("ground truth (3 frames): EPE "), std::string::npos) << run.output;
}

TEST(InferCommand, BidirectionalNetworkWritesConfidence) {
  const std::string video = synthetic_directory("infer_bidirectional", 64, 64, 3);
  const std::string out = fs::path(video).parent_path().string() + "/run";
  const CommandResult run =
      run_tistsl("infer " + video + " --random-weights --preset small --iters 1 --mode " +
                 "bidirectional --window 2 --no-video --out " + out + " --threads 2");
  ASSERT_EQ(run.status, 0) << run.output;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "frame_00000" + std::to_string(i);
    const cv::Mat confidence =
        cv::imread(out + "/confidence/" + name + ".png", cv::IMREAD_UNCHANGED);
    EXPECT_EQ(confidence.type(), CV_16UC1) << name;
    EXPECT_EQ(cv::imread(out + "/vis/" + name + ".png").cols, 3 * 64) << name;  // 3 panels
  }
  const nlohmann::json report = read_json(out + "/run.json");
  EXPECT_EQ(report.at("matcher").at("mode"), "bidirectional");
  EXPECT_EQ(report.at("graph").at("torch_threads"), 1);  // two branches share 2 threads
}

TEST(InferCommand, RunsAPluginStage) {
  const std::string video = synthetic_directory("infer_plugin", 96, 64, 3);
  const std::string out = fs::path(video).parent_path().string() + "/run";
  const CommandResult run =
      run_tistsl("infer " + video + " --matcher sgbm --set sgbm.num_disparities=16 --plugin " +
                 TISTSL_TEMPORAL_MEDIAN_PLUGIN + " --post temporal_median --no-vis --no-video " +
                 "--out " + out);
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json post = read_json(out + "/run.json").at("stages").at("post");
  EXPECT_EQ(post.at(0), "temporal_median");
  EXPECT_FALSE(fs::exists(out + "/vis"));
}

// Runs each case and expects one line "error: ..." holding its message, a non-zero status and
// no run.json in the case's output directory.
void expect_errors(const std::vector<std::pair<std::string, std::string>>& cases,
                   const std::string& out) {
  for (const auto& [arguments, message] : cases) {
    const CommandResult run = run_tistsl(arguments + " --out " + out);
    EXPECT_NE(run.status, 0) << arguments;
    EXPECT_EQ(run.output.rfind("error: ", 0), 0u) << run.output;
    EXPECT_NE(run.output.find(message), std::string::npos) << run.output;
    EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;
    EXPECT_FALSE(fs::exists(out + "/run.json")) << arguments;
  }
}

TEST(InferCommand, BadInputsPrintOneErrorLine) {
  const std::string video = synthetic_directory("infer_errors", 64, 64, 2);
  expect_errors(
      {{"infer /nonexistent/video", "'/nonexistent/video'"},
       {"infer " + video + " --matcher raft", "unknown matcher 'raft'"},
       {"infer " + video + " --weights /nonexistent/w.safetensors", "/nonexistent/w.safetensors"}},
      tistsl::testing::scratch_dir("infer_errors"));
}

TEST(InferCommand, BadOptionsPrintOneErrorLine) {
  const std::string video = synthetic_directory("infer_options", 64, 64, 2);
  expect_errors(
      {{"infer " + video + " --matcher sgbm --mode bidirectional", "needs a temporal matcher"},
       {"infer " + video + " --mode sideways", "--mode must be ip, fvp or bidirectional"},
       {"infer " + video + " --matcher ''",
        "--matcher must be auto, tis, sgbm or a plugin matcher's name, got ''"},
       {"infer " + video + " --iters 0", "--iters must be >= 1, got 0"},
       {"infer " + video + " --precision fp16", "--precision must be fp32, bf16 or auto"},
       {"infer " + video + " --set novalue", "--set expects KEY=VALUE"}},
      tistsl::testing::scratch_dir("infer_options"));
}

TEST(InferCommand, WithoutInputRunsTheEmbeddedSample) {
  const std::string sample = tistsl::testing::source_dir() + "/data/sample_video";
  const std::string out = tistsl::testing::scratch_dir("infer_sample");
  const CommandResult run = run_tistsl("infer --matcher sgbm --no-video --out " + out);
  if (!fs::is_directory(sample)) {
    EXPECT_NE(run.status, 0);
    EXPECT_NE(run.output.find("embedded sample '" + sample + "' is missing"), std::string::npos)
        << run.output;
    return;
  }
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_TRUE(fs::is_regular_file(out + "/run.json"));
}

// Without --matcher and --weights, `infer` runs the network with the committed checkpoint
// (data/weights/), and on the sample it beats SGBM (README: the first command).
TEST(InferCommand, WithoutWeightsUsesTheEmbeddedCheckpoint) {
  const std::string sample = tistsl::testing::source_dir() + "/data/sample_video";
  const std::string weights =
      tistsl::testing::source_dir() + "/data/weights/tistsl_small_synthetic_int8.safetensors";
  ASSERT_TRUE(fs::is_directory(sample)) << sample;
  ASSERT_TRUE(fs::is_regular_file(weights)) << weights << " is committed with the project";
  const std::string out = tistsl::testing::scratch_dir("infer_embedded");
  const CommandResult network = run_tistsl("infer --no-video --threads 2 --out " + out + "/tis");
  ASSERT_EQ(network.status, 0) << network.output;
  EXPECT_NE(network.output.find("the embedded checkpoint (trained on synthetic video only)"),
            std::string::npos)
      << network.output;
  const nlohmann::json tis = read_json(out + "/tis/run.json");
  EXPECT_EQ(tis["matcher"]["name"], "tis") << tis.dump();
  EXPECT_EQ(tis["matcher"]["iters"], 6) << tis.dump();  // FVP's default (default_iters)
  // --precision auto (the default) says what it chose and why, in the header and in run.json.
  const bool bf16 = tis["matcher"]["precision"] == "bf16";
  EXPECT_EQ(tis["matcher"]["precision_reason"],
            bf16 ? "auto: this CPU has native bf16" : "auto: this CPU has no native bf16");
  EXPECT_NE(network.output.find(std::string("precision: ") + (bf16 ? "bf16" : "fp32") + " (auto"),
            std::string::npos)
      << network.output;
  const CommandResult sgbm =
      run_tistsl("infer --matcher sgbm --no-video --threads 2 --out " + out + "/sgbm");
  ASSERT_EQ(sgbm.status, 0) << sgbm.output;
  const double tis_epe = tis["ground_truth"]["epe_px"].get<double>();
  const double sgbm_epe = read_json(out + "/sgbm/run.json")["ground_truth"]["epe_px"].get<double>();
  std::cout << "sample EPE: embedded checkpoint " << tis_epe << " px, SGBM " << sgbm_epe << " px\n";
  EXPECT_LT(tis_epe, sgbm_epe);
  // The sample's EPE with the defaults stays at or below 0.35 px (the ninth pilot's soup: 0.257 in
  // bf16, 0.256 in fp32 with the stored temporal filter 0.4; the checkpoint before it 0.341:
  // data/weights/README.md).
  EXPECT_LE(tis_epe, 0.35);
}

// One rule for every command with matcher flags (tools/cli/matcher_flags.h): no --weights means
// the embedded checkpoint, for --matcher tis as for auto, in infer and in bench alike.
TEST(InferCommand, MatcherTisWithoutWeightsRunsTheEmbeddedCheckpointAsBenchDoes) {
  const std::string weights =
      tistsl::testing::source_dir() + "/data/weights/tistsl_small_synthetic_int8.safetensors";
  const std::string video = synthetic_directory("infer_tis_embedded", 64, 64, 2);
  const std::string out = tistsl::testing::scratch_dir("infer_tis_embedded_out");
  const CommandResult infer = run_tistsl("infer " + video + " --matcher tis --iters 1 --no-vis " +
                                         "--no-video --threads 2 --out " + out);
  ASSERT_EQ(infer.status, 0) << infer.output;
  EXPECT_NE(infer.output.find("the embedded checkpoint"), std::string::npos) << infer.output;
  const nlohmann::json run = read_json(out + "/run.json");
  EXPECT_EQ(run["matcher"]["name"], "tis");
  EXPECT_EQ(run["matcher"]["weights"], weights);

  const CommandResult bench = run_tistsl(
      "bench " + video + " --iters 1 --frames 1 --warmup 0 " + "--threads 2 --json", false);
  ASSERT_EQ(bench.status, 0) << bench.output;
  const nlohmann::json j = nlohmann::json::parse(bench.output);
  EXPECT_EQ(j["matcher"], "tis");
  EXPECT_EQ(j["weights"], weights);
  EXPECT_EQ(j["precision"], run["matcher"]["precision"]);
  EXPECT_EQ(j["summary"], run["matcher"]["summary"]);
}

// --temporal-filter overrides the weights' own filter for one run: the embedded checkpoint's
// (0.4, 4 px) given explicitly changes nothing, 0 gives the paper's FVP, which differs from the
// second frame on; the run says so, and a bad value is one line naming the rule.
TEST(InferCommand, TemporalFilterFlagsOverrideTheWeightsOwn) {
  const std::string video = synthetic_directory("infer_temporal_filter", 64, 64, 3);
  const std::string out = tistsl::testing::scratch_dir("infer_temporal_filter_out");
  const auto run = [&](const std::string& name, const std::string& flags) {
    const CommandResult result =
        run_tistsl("infer " + video + " --iters 2 --no-vis --no-video " +
                   "--precision fp32 --threads 2 --out " + out + "/" + name + " " + flags);
    EXPECT_EQ(result.status, 0) << result.output;
    std::vector<cv::Mat> frames;
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(out + "/" + name + "/disparity")) {
      names.push_back(entry.path().string());
    }
    std::sort(names.begin(), names.end());
    for (const std::string& path : names) frames.push_back(stages::read_pfm(path));
    return frames;
  };
  const std::vector<cv::Mat> own = run("own", "");
  const std::vector<cv::Mat> same = run("same", "--temporal-filter 0.4 --temporal-filter-px 4");
  const std::vector<cv::Mat> paper = run("paper", "--temporal-filter 0");
  ASSERT_EQ(own.size(), 3u);
  ASSERT_EQ(same.size(), 3u);
  ASSERT_EQ(paper.size(), 3u);
  for (int t = 0; t < 3; ++t) EXPECT_EQ(cv::norm(own[t], same[t], cv::NORM_INF), 0.0) << t;
  EXPECT_EQ(cv::norm(own[0], paper[0], cv::NORM_INF), 0.0);  // the first frame has no neighbour
  EXPECT_GT(cv::norm(own[2], paper[2], cv::NORM_INF), 1e-4);
  const nlohmann::json paper_run = read_json(out + "/paper/run.json");
  EXPECT_NE(paper_run["matcher"]["summary"].get<std::string>().find(
                "temporal filter 0, 4 px (requested)"),
            std::string::npos)
      << paper_run.dump();
  const CommandResult bad =
      run_tistsl("infer " + video + " --temporal-filter 2 --no-video --out " + out + "/bad");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("temporal_filter must be in [0, 1], got 2"), std::string::npos)
      << bad.output;
}

}  // namespace
}  // namespace tistsl::tools
