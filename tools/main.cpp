// tistsl: one binary, one table of subcommands, one place where errors become `error: ...`.
#include <c10/util/Exception.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <exception>
#include <iostream>

#include "pipeline/builtin_stages.h"
#include "pipeline/memory_policy.h"
#include "pipeline/stage_registry.h"
#include "tools/cli/bench_command.h"
#include "tools/cli/bench_model.h"
#include "tools/cli/config_file.h"
#include "tools/cli/convert_command.h"
#include "tools/cli/eval_command.h"
#include "tools/cli/infer_command.h"
#include "tools/cli/predict_command.h"
#include "tools/cli/protocol_command.h"
#include "tools/cli/rectify_command.h"
#include "tools/cli/stages_command.h"
#include "tools/cli/synth_command.h"
#include "tools/cli/train_command.h"

int main(int argc, char** argv) {
  tistsl::pipeline::install_caching_allocator();
  CLI::App app{"tistsl: temporally consistent stereo matching for surgical stereo video"};
  app.require_subcommand(1);
  tistsl::pipeline::StageRegistry registry;  // built-in stages by one explicit call; plugins later
  tistsl::pipeline::register_builtin_stages(registry);
  tistsl::tools::add_infer_command(app, registry);
  tistsl::tools::add_stages_command(app, registry);
  tistsl::tools::add_predict_command(app);
  tistsl::tools::add_rectify_command(app);
  tistsl::tools::add_eval_command(app);
  tistsl::tools::add_synth_command(app);
  tistsl::tools::add_train_command(app);
  tistsl::tools::add_protocol_command(app, registry);
  tistsl::tools::add_convert_command(app);
  CLI::App* bench = app.add_subcommand("bench", "throughput benchmarks");
  bench->require_subcommand(0, 1);  // `tistsl bench` alone benchmarks the pipeline
  tistsl::tools::add_bench_model_command(*bench);
  tistsl::tools::add_bench_command(*bench, registry);
  tistsl::tools::add_config_option_to_subcommands(app);
  try {
    std::vector<std::string> args =
        tistsl::tools::expand_config_files(app, std::vector<std::string>(argv + 1, argv + argc));
    std::reverse(args.begin(), args.end());  // CLI11 parses a reversed vector
    app.parse(args);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  } catch (const c10::Error& error) {
    std::cerr << "error: " << error.what_without_backtrace() << "\n";
    return 1;
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
