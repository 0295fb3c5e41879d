// `tistsl eval` end to end: the real binary on a metrics fixture case, on a synthetic sequence
// with a comparison, a report and confidence maps, and on bad inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "stages/io/pfm.h"
#include "stages/post/writers.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++count;
  }
  return count;
}

// A textured slanted surface drifting right by one pixel per frame: left images, exact ground
// truth, and two predictions with small and large noise.
void write_synthetic_sequence(const fs::path& root, int frames) {
  for (const char* dir : {"left/clip", "gt/clip", "good/clip", "noisy/clip"}) {
    fs::create_directories(root / dir);
  }
  cv::RNG rng(7);
  for (int t = 0; t < frames; ++t) {
    cv::Mat gt(48, 64, CV_32FC1), left(48, 64, CV_8UC3);
    for (int y = 0; y < gt.rows; ++y) {
      for (int x = 0; x < gt.cols; ++x) {
        gt.at<float>(y, x) = 20.0f + 0.2f * static_cast<float>(x - t) + 0.1f * y;
        const int shade = ((x - t) / 4 + y / 4) % 2 ? 200 : 60;
        left.at<cv::Vec3b>(y, x) = cv::Vec3b(shade, shade / 2, 255 - shade);
      }
    }
    cv::Mat small(gt.size(), CV_32FC1), large(gt.size(), CV_32FC1);
    rng.fill(small, cv::RNG::NORMAL, 0.0, 0.3);
    rng.fill(large, cv::RNG::NORMAL, 0.0, 2.0);
    const std::string name = std::to_string(t);
    stages::write_pfm((root / "gt/clip" / (name + ".pfm")).string(), gt);
    stages::write_pfm((root / "good/clip" / (name + ".pfm")).string(), gt + small);
    stages::write_pfm((root / "noisy/clip" / (name + ".pfm")).string(), gt + large);
    cv::imwrite((root / "left/clip" / (name + ".png")).string(), left);
  }
}

TEST(EvalCommand, ReproducesAMetricsFixtureCase) {
  TISTSL_REQUIRE_SHARED(shared);
  const fs::path dir = fs::path(shared) / "fixtures/metrics/case0";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is absent";
  const fs::path out = tistsl::testing::scratch_dir("eval_fixture");
  const CommandResult run =
      run_tistsl("eval --pred " + (dir / "pred").string() + " --gt " + (dir / "gt").string() +
                 " --flow " + (dir / "flow").string() + " --json " + (out / "m.json").string() +
                 " --csv " + (out / "m.csv").string());
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("summary"), std::string::npos) << run.output;
  const nlohmann::json got = nlohmann::json::parse(read_text(out / "m.json"));
  const nlohmann::json expected = nlohmann::json::parse(read_text(dir / "expected.json"));
  for (const auto& [key, value] : expected.at("summary").items()) {
    const double tolerance = key == "TEPE_r" ? 1e-3 : 1e-6;  // see codd_fixture_test.cpp
    EXPECT_NEAR(got.at("summary").at(key).get<double>(), value.get<double>(),
                tolerance * std::abs(value.get<double>()))
        << key;
  }
  EXPECT_EQ(got.at("sequences").size(), expected.at("sequences").size());
  EXPECT_EQ(count_of(read_text(out / "m.csv"), "\n"), 1u + 3u + 1u);  // header, 3 seqs, summary
}

TEST(EvalCommand, ComparesTwoMethodsAndWritesASelfContainedReport) {
  const fs::path root = tistsl::testing::scratch_dir("eval_synthetic");
  write_synthetic_sequence(root, 6);
  // SCARED-style reprojection matrix: f = 500 px, baseline = 1 / 0.25 = 4 mm.
  std::ofstream(root / "reprojection.json")
      << R"({"reprojection-matrix": [[1, 0, 0, -32], [0, 1, 0, -24], [0, 0, 0, 500],)"
      << R"( [0, 0, 0.25, 0]]})";
  const fs::path report = root / "out/report.html";
  const CommandResult run = run_tistsl(
      "eval --pred " + (root / "good").string() + " --name good --compare " +
      (root / "noisy").string() + " --compare-name noisy --gt " + (root / "gt").string() +
      " --left " + (root / "left").string() + " --json " + (root / "out/m.json").string() +
      " --calibration " + (root / "reprojection.json").string() + " --report " + report.string());
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json json = nlohmann::json::parse(read_text(root / "out/m.json"));
  const nlohmann::json& other = json.at("compare_result");
  const double good = json.at("summary").at("EPE_px").get<double>();
  EXPECT_LT(good, 0.4);
  EXPECT_GT(other.at("summary").at("EPE_px").get<double>(), 1.2);
  // Depth = 2000 / d mm at d = 20..33 px: a 0.24 px mean error is about 0.5..1.2 mm.
  const double depth_good = json.at("summary").at("depth_MAE_mm").get<double>();
  EXPECT_GT(depth_good, 0.3);
  EXPECT_LT(depth_good, 1.5);
  EXPECT_GT(other.at("summary").at("depth_MAE_mm").get<double>(), 4 * depth_good);
  // Six frames, EPE far apart: both paired tests reject equality.
  EXPECT_LT(json.at("comparison").at("EPE_px").at("t_test").at("p_value").get<double>(), 1e-3);
  EXPECT_EQ(json.at("comparison").at("EPE_px").at("wilcoxon").at("method"), "wilcoxon exact");
  const std::string html = read_text(report);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  // left frame, left profile, ground truth, 2 profiles, 2 x 3 error maps, TEPE and EPE curves.
  EXPECT_EQ(count_of(html, "src=\"data:image/png;base64,"), 13u);
  EXPECT_NE(html.find("Paired tests: good vs noisy"), std::string::npos);
  EXPECT_NE(html.find("tistsl eval --pred"), std::string::npos);
}

TEST(EvalCommand, DynamicStereoProtocolPoolsFramesWithoutFlow) {
  const fs::path root = tistsl::testing::scratch_dir("eval_dynamic_stereo");
  write_synthetic_sequence(root, 3);
  const CommandResult run =
      run_tistsl("eval --protocol dynamicstereo --pred " + (root / "good").string() + " --gt " +
                 (root / "gt").string() + " --csv " + (root / "m.csv").string());
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("(protocol dynamicstereo)"), std::string::npos) << run.output;
  const std::string csv = read_text(root / "m.csv");
  EXPECT_EQ(csv.rfind("sequence,frames,EPE_px,", 0), 0u);
  EXPECT_NE(csv.find("\nclip,3,0.2"), std::string::npos) << csv;  // mean |N(0, 0.3)| = 0.24
}

// Confidence of the noisy prediction as `tistsl infer --mode bidirectional` writes it
// (confidence/NAME.png, 16-bit): W = 0.2 where the error exceeds 1 px, else 0.9, so 1 - W ranks
// every bad pixel first.
void write_noisy_confidence(const fs::path& root, int frames) {
  const std::unique_ptr<stages::SinkStage> writer =
      stages::create_confidence_writer((root / "run").string());
  writer->begin({});
  for (int t = 0; t < frames; ++t) {
    const std::string name = std::to_string(t);
    const cv::Mat error =
        cv::abs(stages::read_pfm((root / "noisy/clip" / (name + ".pfm")).string()) -
                stages::read_pfm((root / "gt/clip" / (name + ".pfm")).string()));
    stages::FrameResult result;
    result.frame.name = name;
    result.confidence = cv::Mat(error.size(), CV_32FC1, cv::Scalar(0.9));
    result.confidence.setTo(0.2, error > 1.0f);
    writer->consume(result);
  }
  writer->finish();
}

TEST(EvalCommand, ConfidenceAddsAurocAndMeanPerSequenceAndSummary) {
  const fs::path root = tistsl::testing::scratch_dir("eval_confidence");
  write_synthetic_sequence(root, 3);
  write_noisy_confidence(root, 3);
  const CommandResult run =
      run_tistsl("eval --pred " + (root / "noisy").string() + " --gt " + (root / "gt").string() +
                 " --confidence " + (root / "run/confidence").string() + " --json " +
                 (root / "m.json").string() + " --csv " + (root / "m.csv").string());
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("confidence_auroc"), std::string::npos) << run.output;
  const nlohmann::json json = nlohmann::json::parse(read_text(root / "m.json"));
  for (const nlohmann::json* values : {&json.at("summary"), &json.at("sequences").at("clip")}) {
    EXPECT_DOUBLE_EQ(values->at("confidence_auroc").get<double>(), 1.0);
    // N(0, 2) errors: P(|e| > 1) = 0.62, and the mean W follows that share.
    const double bad = values->at("error_gt1px_pct").get<double>();
    EXPECT_NEAR(bad, 62.0, 6.0);
    EXPECT_NEAR(values->at("confidence_mean").get<double>(), 0.9 - 0.7 * bad / 100.0, 1e-4);
    EXPECT_NEAR(values->at("confidence_low_pct").get<double>(), bad, 1e-9);
  }
  EXPECT_NE(read_text(root / "m.csv").find(",confidence_auroc,confidence_mean,"),
            std::string::npos);
  // Without --confidence nothing changes.
  const CommandResult plain =
      run_tistsl("eval --pred " + (root / "noisy").string() + " --gt " + (root / "gt").string() +
                 " --json " + (root / "p.json").string());
  ASSERT_EQ(plain.status, 0) << plain.output;
  EXPECT_FALSE(
      nlohmann::json::parse(read_text(root / "p.json")).at("summary").contains("confidence_auroc"));
}

TEST(EvalCommand, ReadsTheConfidenceThatInferWrites) {
  const fs::path root = tistsl::testing::scratch_dir("eval_confidence_infer");
  const std::string video = (root / "video").string(), out = (root / "run").string();
  ASSERT_EQ(run_tistsl("synth --out " + video + " --width 64 --height 64 --frames 3").status, 0);
  const CommandResult infer =
      run_tistsl("infer " + video + " --random-weights --preset small --iters 1 --mode " +
                 "bidirectional --window 2 --no-video --no-vis --out " + out + " --threads 2");
  ASSERT_EQ(infer.status, 0) << infer.output;
  const CommandResult run =
      run_tistsl("eval --pred " + out + "/disparity --gt " + video + "/disparity --confidence " +
                 out + "/confidence --json " + (root / "m.json").string());
  ASSERT_EQ(run.status, 0) << run.output;
  // The mean W over the valid ground-truth pixels, read here straight from the 16-bit PNGs.
  double sum = 0.0;
  std::size_t count = 0;
  for (int t = 0; t < 3; ++t) {
    const std::string name = "/frame_00000" + std::to_string(t);
    const cv::Mat w = cv::imread(out + "/confidence" + name + ".png", cv::IMREAD_UNCHANGED);
    const cv::Mat gt = stages::read_pfm(video + "/disparity" + name + ".pfm");
    ASSERT_EQ(w.type(), CV_16UC1);
    for (int y = 0; y < gt.rows; ++y) {
      for (int x = 0; x < gt.cols; ++x) {
        if (!(gt.at<float>(y, x) > 1.0f && gt.at<float>(y, x) < 210.0f)) continue;
        sum += w.at<uint16_t>(y, x) / 65535.0;
        ++count;
      }
    }
  }
  ASSERT_GT(count, 0u);
  const nlohmann::json summary = nlohmann::json::parse(read_text(root / "m.json")).at("summary");
  EXPECT_NEAR(summary.at("confidence_mean").get<double>(), sum / count, 1e-6);
  EXPECT_TRUE(summary.contains("confidence_auroc"));  // null when random weights miss everywhere
}

TEST(EvalCommand, BadConfidenceFilesGiveOneErrorLineAndNoOutput) {
  const fs::path root = tistsl::testing::scratch_dir("eval_confidence_errors");
  write_synthetic_sequence(root, 2);
  write_noisy_confidence(root, 2);
  const fs::path json = root / "never.json";
  const std::string command = "eval --pred " + (root / "noisy").string() + " --gt " +
                              (root / "gt").string() + " --confidence " +
                              (root / "run/confidence").string() + " --json " + json.string();
  fs::remove(root / "run/confidence/1.png");
  stages::write_pfm((root / "run/confidence/1.pfm").string(),
                    cv::Mat(48, 64, CV_32FC1, cv::Scalar(1.25)));
  const CommandResult range = run_tistsl(command);
  EXPECT_NE(range.status, 0);
  EXPECT_EQ(range.output,
            "error: confidence '" + (root / "run/confidence/1.pfm").string() +
                "': values must be finite and within [0, 1], got 1.250000 at (0, 0)\n");
  fs::remove(root / "run/confidence/1.pfm");
  const CommandResult missing = run_tistsl(command);
  EXPECT_NE(missing.status, 0);
  EXPECT_EQ(missing.output, "error: sequence 'clip' frame 1: no confidence file '" +
                                (root / "run/confidence/1").string() +
                                ".png' or '.pfm' for prediction '" +
                                (root / "noisy/clip/1.pfm").string() + "'\n");
  EXPECT_FALSE(fs::exists(json));
}

TEST(EvalCommand, MismatchedFoldersGiveOneErrorLineAndNoOutput) {
  const fs::path root = tistsl::testing::scratch_dir("eval_errors_folders");
  write_synthetic_sequence(root, 2);
  fs::rename(root / "noisy/clip", root / "noisy/other");
  const fs::path json = root / "never.json";
  const CommandResult names = run_tistsl("eval --pred " + (root / "noisy").string() + " --gt " +
                                         (root / "gt").string() + " --json " + json.string());
  EXPECT_NE(names.status, 0);
  EXPECT_EQ(names.output,
            "error: predictions and ground truth hold different sequences: predictions [other], "
            "ground truth [clip]\n");
  EXPECT_FALSE(fs::exists(json));

  stages::write_pfm((root / "good/clip/1.pfm").string(), cv::Mat(4, 4, CV_32FC1, cv::Scalar(1)));
  const CommandResult size = run_tistsl("eval --pred " + (root / "good").string() + " --gt " +
                                        (root / "gt").string() + " --json " + json.string());
  EXPECT_NE(size.status, 0);
  EXPECT_NE(size.output.find("error: sequence 'clip' frame 1: prediction '" +
                             (root / "good/clip/1.pfm").string() + "' is 4x4 but ground truth '"),
            std::string::npos)
      << size.output;
  EXPECT_FALSE(fs::exists(json));
}

TEST(EvalCommand, BadFilesAndOptionsGiveOneErrorLine) {
  const fs::path root = tistsl::testing::scratch_dir("eval_errors_files");
  write_synthetic_sequence(root, 2);
  std::ofstream((root / "gt/clip/1.pfm").string()) << "garbage";
  const CommandResult unreadable =
      run_tistsl("eval --pred " + (root / "good").string() + " --gt " + (root / "gt").string());
  EXPECT_NE(unreadable.status, 0);
  EXPECT_NE(unreadable.output.find("error: PFM '" + (root / "gt/clip/1.pfm").string() + "'"),
            std::string::npos)
      << unreadable.output;

  const CommandResult protocol = run_tistsl("eval --pred " + (root / "good").string() + " --gt " +
                                            (root / "good").string() + " --protocol kitti");
  EXPECT_NE(protocol.status, 0);
  EXPECT_EQ(protocol.output, "error: protocol must be codd or dynamicstereo, got 'kitti'\n");
}

}  // namespace
}  // namespace tistsl::tools
