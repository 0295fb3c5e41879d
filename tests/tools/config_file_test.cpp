#include "tools/cli/config_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/test_paths.h"
#include "tests/tools/tistsl_process.h"

namespace tistsl::tools {
namespace {

namespace fs = std::filesystem;
using Args = std::vector<std::string>;

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = tistsl::testing::scratch_dir("config_file") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

struct ToyCli {
  ToyCli() {
    CLI::App* infer = app.add_subcommand("infer");
    infer->add_option("--iters", iters);
    infer->add_option("--precision", precision);
    infer->add_flag("--ply", ply);
    infer->add_option("input", input);
    CLI::App* protocol = app.add_subcommand("protocol");
    protocol->add_option("--config", own_config);
    add_config_option_to_subcommands(app);
  }
  CLI::App app;
  int iters = 0;
  std::string precision, input, own_config;
  bool ply = false;
};

std::string error_of(ToyCli& cli, const Args& args) {
  try {
    expand_config_files(cli.app, args);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigFile, InsertsTheFilesOptionsWhereConfigStood) {
  ToyCli cli;
  const std::string path = write_file("a.toml", "iters = 8\nprecision = \"bf16\"\nply = true\n");
  EXPECT_EQ(expand_config_files(cli.app, {"infer", "--config", path, "video"}),
            (Args{"infer", "--iters", "8", "--precision", "bf16", "--ply", "video"}));
  EXPECT_EQ(expand_config_files(cli.app, {"infer", "--config=" + path}),
            (Args{"infer", "--iters", "8", "--precision", "bf16", "--ply"}));
}

TEST(ConfigFile, CommandLineOptionsOverrideTheFile) {
  ToyCli cli;
  const std::string path = write_file("b.ini", "[infer]\niters=8\nply=false\n");
  Args args = expand_config_files(cli.app, {"infer", "--config", path, "--iters=3"});
  EXPECT_EQ(args, (Args{"infer", "--iters=3"}));
  std::reverse(args.begin(), args.end());
  cli.app.parse(args);
  EXPECT_EQ(cli.iters, 3);
  EXPECT_FALSE(cli.ply);
}

TEST(ConfigFile, BadFilesAreOneLineNamingTheFileAndTheRule) {
  ToyCli cli;
  const std::string unknown = write_file("c.toml", "iterations = 8\n");
  EXPECT_EQ(error_of(cli, {"infer", "--config", unknown}),
            "config '" + unknown + "': 'iterations' is not an option of `infer`");
  const std::string flag = write_file("d.toml", "ply = \"maybe\"\n");
  EXPECT_EQ(error_of(cli, {"infer", "--config", flag}),
            "config '" + flag + "': flag 'ply' must be true or false");
  const std::string section = write_file("e.toml", "[train]\nsteps = 3\n");
  EXPECT_EQ(error_of(cli, {"infer", "--config", section}),
            "config '" + section + "': section [train] is not `infer`");
  EXPECT_EQ(error_of(cli, {"--config", section}),
            "config '" + section + "': give --config after a subcommand");
  EXPECT_NE(error_of(cli, {"infer", "--config", "/nonexistent.toml"}).find("config '/nonexistent"),
            std::string::npos);
}

TEST(ConfigFile, LeavesASubcommandsOwnConfigOptionAlone) {
  ToyCli cli;
  EXPECT_EQ(expand_config_files(cli.app, {"protocol", "--config", "p.json"}),
            (Args{"protocol", "--config", "p.json"}));
}

TEST(ConfigFile, TheBinaryReadsASubcommandsConfig) {
  const std::string path = write_file("synth.toml", "width = 64\nheight = 32\nframes = 2\n");
  const fs::path out = fs::path(tistsl::testing::scratch_dir("config_file_synth")) / "video";
  const auto run = tistsl::testing::run_tistsl("synth --config " + path + " --frames 3 --out " +
                                               out.string());
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("3 frames 64x32"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace tistsl::tools
