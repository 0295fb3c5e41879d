// tistsl: one binary, one table of subcommands, one place where errors become `error: ...`.
#include <c10/util/Exception.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "pipeline/memory_policy.h"
#include "tools/cli/bench_model.h"
#include "tools/cli/predict_command.h"

int main(int argc, char** argv) {
  tistsl::pipeline::install_caching_allocator();
  CLI::App app{"tistsl: temporally consistent stereo matching for surgical stereo video"};
  app.require_subcommand(1);
  tistsl::tools::add_predict_command(app);
  CLI::App* bench = app.add_subcommand("bench", "throughput benchmarks");
  bench->require_subcommand(1);
  tistsl::tools::add_bench_model_command(*bench);
  try {
    app.parse(argc, argv);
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
