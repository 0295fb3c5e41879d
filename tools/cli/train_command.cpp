#include "tools/cli/train_command.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <variant>
#include <vector>

#include "pipeline/thread_budget.h"
#include "pipeline/v2v_training_graph.h"
#include "stages/training/train_fields.h"
#include "stages/training/train_run.h"
#include "stages/training/training_data.h"
#include "tools/cli/train_launcher.h"

namespace tistsl::tools {

namespace {

struct TrainArguments {
  stages::TrainConfig config;
  std::string data;  // comma-separated folders
  std::string crop = "256x320";
  int nproc = 0;  // > 0: start this many local data-parallel ranks
};

// --nproc: this command line again as ranks 0..nproc-1 meeting at a file store in the run
// directory; without --threads each rank gets an equal share of the cores.
void launch_ranks(const stages::TrainConfig& config, int nproc) {
  if (config.world_size != 1 || config.rank != 0 || !config.dist_store.empty()) {
    throw std::invalid_argument("--nproc starts its own ranks: it takes no --world-size, --rank " +
                                std::string("or --dist-store"));
  }
  stages::validate(config);
  std::filesystem::create_directories(config.out);
  const std::string store = (std::filesystem::path(config.out) / "dist_store").string();
  std::vector<std::string> command = without_nproc(own_command_line());
  if (config.threads == 0) {  // "every core" split between the ranks, never oversubscribed
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    command.push_back("--threads");
    command.push_back(std::to_string(std::max(1, cores / nproc)));
  }
  run_local_ranks(command, nproc, store);
  std::cout << "trained with " << nproc << " data-parallel processes; files in " << config.out
            << "\n";
}

// The graph for v2v unless --engine sequential; the sequential loop for the other stages.
stages::StepLoop step_loop(const stages::TrainConfig& config, int threads) {
  if (config.stage != "v2v" || config.engine == "sequential") return stages::run_sequential_steps;
  pipeline::V2VGraphOptions options;
  options.max_clips_in_flight = static_cast<std::size_t>(config.clips_in_flight);
  options.threads = threads;
  return [options](stages::TrainingSteps& steps) { pipeline::run_v2v_graph(steps, options); };
}

}  // namespace

// Each default is shown where it is a value rather than "decided elsewhere" (-1, empty).
void add_train_field_flags(CLI::App* command, stages::TrainConfig& c) {
  for (const stages::TrainField& field : stages::train_fields()) {
    if (!field.flag) continue;
    const std::string name = stages::flag_name(field);
    CLI::Option* option = std::visit(
        [&](auto member) -> CLI::Option* {
          auto& value = c.*member;
          using T = std::decay_t<decltype(value)>;
          if constexpr (std::is_same_v<T, bool>) {
            if (field.negated) {
              return command->add_flag_callback(
                  name, [&value] { value = false; }, field.help);
            }
            return command->add_flag(name, value, field.help);
          } else {
            CLI::Option* o = command->add_option(name, value, field.help);
            if constexpr (std::is_same_v<T, std::string>) {
              if (!value.empty()) o->capture_default_str();
            } else if constexpr (std::is_same_v<T, double>) {
              if (value != -1) o->capture_default_str();
            } else {
              o->capture_default_str();
            }
            return o;
          }
        },
        field.member);
    if (field.required) option->required()->default_str("");
  }
}

void run_train(const stages::TrainConfig& config) {
  stages::validate(config);
  pipeline::ThreadBudget budget(config.threads);
  std::ofstream discard;  // never opened: ranks other than 0 print nothing
  std::ostream& out = config.rank == 0 ? std::cout : discard;
  const stages::TrainSummary summary =
      stages::run_training(config, out, step_loop(config, budget.threads()));
  out << "trained steps " << summary.first_step << ".." << summary.last_step << " of "
      << config.steps << " in " << summary.seconds << " s (" << summary.pairs_per_second
      << " pairs/s, " << budget.threads() << " threads), loss " << summary.final_loss << "; ";
  if (summary.weights.empty()) {
    out << "checkpoint in " << config.out << ", continue with --resume\n";
  } else {
    out << "weights written to " << summary.weights << "\n";
  }
}

void add_train_command(CLI::App& app) {
  auto args = std::make_shared<TrainArguments>();
  stages::TrainConfig& c = args->config;
  CLI::App* command = app.add_subcommand(
      "train", "train the network: supervised pretraining, then the I2V and V2V stages");
  add_train_field_flags(command, c);
  command->add_option("--data", args->data, "training folders, comma-separated")->required();
  command->add_option("--crop", args->crop, "training crop HxW, px, multiples of 32")
      ->capture_default_str();
  command->add_option("--nproc", args->nproc,
                      "start this many local data-parallel ranks, each with --batch samples");
  command->get_option("--init")->check(CLI::ExistingFile);
  std::string kinds;
  for (const std::string& kind : stages::training_data_kinds()) {
    kinds += (kinds.empty() ? "" : "|") + kind;
  }
  command->get_option("--dataset")->description("kind of the folders: " + kinds);
  command->callback([args] {
    stages::TrainConfig config = args->config;
    config.data.clear();
    std::size_t begin = 0;
    while (begin <= args->data.size()) {
      const std::size_t comma = std::min(args->data.find(',', begin), args->data.size());
      if (comma > begin) config.data.push_back(args->data.substr(begin, comma - begin));
      begin = comma + 1;
    }
    stages::parse_crop(args->crop, config);
    if (args->nproc > 0) {
      launch_ranks(config, args->nproc);
    } else {
      run_train(config);
    }
  });
}

}  // namespace tistsl::tools
