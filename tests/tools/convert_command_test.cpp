// `tistsl convert` end to end: a small-preset network's weights rewritten as int8 and f16 load
// back into the same architecture, close to the original.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "model/options.h"
#include "model/safetensors.h"
#include "model/tis_stereo.h"
#include "model/weights.h"
#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using tistsl::testing::CommandResult;
using tistsl::testing::run_tistsl;

double max_relative_parameter_error(model::TisStereo& a, model::TisStereo& b) {
  double worst = 0.0;
  const auto pa = a->named_parameters();
  const auto pb = b->named_parameters();
  for (const auto& item : pa) {
    const torch::Tensor x = item.value();
    const torch::Tensor y = pb[item.key()];
    const double scale = x.abs().max().item<double>();
    if (scale > 0) worst = std::max(worst, (x - y).abs().max().item<double>() / scale);
  }
  return worst;
}

TEST(ConvertCommand, Int8AndFloat16FilesLoadBackCloseToTheOriginal) {
  const fs::path dir = tistsl::testing::scratch_dir("convert_command");
  torch::manual_seed(11);
  model::TisStereo original(model::TisOptions::small());
  const std::string f32 = (dir / "f32.safetensors").string();
  model::save_weights(*original, f32);
  for (const std::string storage : {"int8", "f16"}) {
    const std::string out = (dir / (storage + ".safetensors")).string();
    const CommandResult run =
        run_tistsl("convert --in " + f32 + " --out " + out + " --storage " + storage);
    ASSERT_EQ(run.status, 0) << run.output;
    EXPECT_NE(run.output.find("wrote " + out + " (" + storage), std::string::npos) << run.output;
    model::TisStereo loaded(model::TisOptions::small());
    model::load_weights(*loaded, out);
    const double error = max_relative_parameter_error(original, loaded);
    // int8: at most half a step of 1/127 of the channel's largest weight; f16: ~1e-3.
    EXPECT_LT(error, storage == "int8" ? 0.5 / 127 + 1e-6 : 1e-3) << storage;
    EXPECT_GT(error, 0.0) << storage;
  }
  EXPECT_LT(fs::file_size(dir / "int8.safetensors"), fs::file_size(f32) * 3 / 10);
}

TEST(ConvertCommand, BadStorageIsOneErrorLineAndWritesNothing) {
  const fs::path dir = tistsl::testing::scratch_dir("convert_command_bad");
  model::TisStereo network(model::TisOptions::small());
  const std::string f32 = (dir / "f32.safetensors").string();
  model::save_weights(*network, f32);
  const std::string out = (dir / "out.safetensors").string();
  const CommandResult run = run_tistsl("convert --in " + f32 + " --out " + out + " --storage q4");
  EXPECT_NE(run.status, 0);
  EXPECT_EQ(run.output, "error: unknown weight storage 'q4' (known: f32, f16, int8)\n");
  EXPECT_FALSE(fs::exists(out));
}

TEST(ConvertCommand, BlendIsTheWeightedMeanOfTwoNetworksParameterByParameter) {
  const fs::path dir = tistsl::testing::scratch_dir("convert_command_blend");
  torch::manual_seed(12);
  model::TisStereo a(model::TisOptions::small());
  model::TisStereo b(model::TisOptions::small());
  const std::string fa = (dir / "a.safetensors").string();
  const std::string fb = (dir / "b.safetensors").string();
  model::save_weights(*a, fa);
  model::save_weights(*b, fb);
  const std::string out = (dir / "blend.safetensors").string();
  const CommandResult run = run_tistsl("convert --in " + fa + " --out " + out +
                                       " --storage f32 --blend " + fb + " --blend-weight 0.25");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("blended 0.25 toward " + fb), std::string::npos) << run.output;
  model::TisStereo blended(model::TisOptions::small());
  model::load_weights(*blended, out);
  const auto pa = a->named_parameters();
  const auto pb = b->named_parameters();
  double worst = 0.0, moved = 0.0;
  for (const auto& item : blended->named_parameters()) {
    const torch::Tensor expected = 0.75 * pa[item.key()] + 0.25 * pb[item.key()];
    worst = std::max(worst, (item.value() - expected).abs().max().item<double>());
    moved = std::max(moved, (item.value() - pa[item.key()]).abs().max().item<double>());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(moved, 1e-3);  // the blend is not just a copy of --in
}

// The temporal filter stored as the weights' own inference default, and kept when not given.
TEST(ConvertCommand, TemporalFilterIsWrittenIntoTheMetadataAndKeptOtherwise) {
  const fs::path dir = tistsl::testing::scratch_dir("convert_command_filter");
  model::TisStereo network(model::TisOptions::small());
  const std::string f32 = (dir / "f32.safetensors").string();
  model::save_weights(*network, f32);
  const std::string set = (dir / "set.safetensors").string();
  const CommandResult run = run_tistsl("convert --in " + f32 + " --out " + set +
                                       " --temporal-filter 0.3 --temporal-filter-px 2.5");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("temporal_filter 0.3"), std::string::npos) << run.output;
  const model::SafetensorsFile written = model::read_safetensors(set);
  EXPECT_EQ(written.metadata.at("temporal_filter"), "0.3");
  EXPECT_EQ(written.metadata.at("temporal_filter_px"), "2.5");
  const std::string kept = (dir / "kept.safetensors").string();
  ASSERT_EQ(run_tistsl("convert --in " + set + " --out " + kept + " --storage f16").status, 0);
  EXPECT_EQ(model::read_safetensors(kept).metadata.at("temporal_filter"), "0.3");
  const std::string bad = (dir / "bad.safetensors").string();
  const CommandResult out_of_range =
      run_tistsl("convert --in " + f32 + " --out " + bad + " --temporal-filter 1.5");
  EXPECT_NE(out_of_range.status, 0);
  EXPECT_NE(out_of_range.output.find("--temporal-filter"), std::string::npos)
      << out_of_range.output;
  EXPECT_FALSE(fs::exists(bad));
}

TEST(ConvertCommand, BlendingAnotherArchitectureIsOneErrorLineAndWritesNothing) {
  const fs::path dir = tistsl::testing::scratch_dir("convert_command_blend_bad");
  model::TisStereo small(model::TisOptions::small());
  model::TisStereo official(model::TisOptions{});
  const std::string fs_small = (dir / "small.safetensors").string();
  const std::string fs_official = (dir / "official.safetensors").string();
  model::save_weights(*small, fs_small);
  model::save_weights(*official, fs_official);
  const std::string out = (dir / "out.safetensors").string();
  const CommandResult run =
      run_tistsl("convert --in " + fs_small + " --out " + out + " --blend " + fs_official);
  EXPECT_NE(run.status, 0);
  EXPECT_EQ(run.output.rfind("error: weights '" + fs_official + "': ", 0), 0u) << run.output;
  EXPECT_NE(run.output.find("not the same architecture"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find('\n'), run.output.size() - 1) << run.output;
  EXPECT_FALSE(fs::exists(out));
  const CommandResult alone = run_tistsl("convert --in " + fs_small + " --out " + out +
                                         " --blend-weight 0.5");  // a weight without --blend
  EXPECT_NE(alone.status, 0);
  EXPECT_NE(alone.output.find("--blend-weight requires --blend"), std::string::npos)
      << alone.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace tistsl::tools
