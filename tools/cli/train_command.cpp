#include "tools/cli/train_command.h"

#include <algorithm>
#include <iostream>
#include <memory>
#include <string>

#include "pipeline/thread_budget.h"
#include "stages/training/train_run.h"
#include "stages/training/training_data.h"

namespace tistsl::tools {

namespace {

struct TrainArguments {
  stages::TrainConfig config;
  std::string data;  // comma-separated folders
  std::string crop = "256x320";
  bool no_augment = false;
};

void add_ablation_flags(CLI::App* command, TrainArguments& args) {
  stages::TrainConfig& c = args.config;
  command->add_flag("--no-video", c.no_video,
                    "ablation (i2v): no clip term, labelled images only (Table III row 1)");
  command->add_flag("--no-fvp", c.no_fvp,
                    "ablation: the student's clip term in IP mode instead of FVP (row 2)");
  command->add_flag("--no-stcfm", c.no_stcfm, "ablation (v2v): ST-CFM weight W = 1 (row 4)");
  command->add_option("--eps", c.eps, "ST-CFM sharpness, 1/px (Table IV)")->capture_default_str();
  command->add_option("--tau", c.tau, "ST-CFM threshold, px (Table IV)")->capture_default_str();
  command->add_flag("--no-augment", args.no_augment,
                    "no IGEV augmentation: a plain random crop only");
}

void add_run_options(CLI::App* command, stages::TrainConfig& c) {
  command->add_option("--seed", c.seed, "data order, augmentation and initialisation seed")
      ->capture_default_str();
  command->add_option("--threads", c.threads, "LibTorch threads (0 = all cores)")
      ->capture_default_str();
  command->add_option("--device", c.device, "cpu | cuda | cuda:N")->capture_default_str();
  command->add_flag("--resume", c.resume, "continue the run in --out from its checkpoint");
  command->add_option("--checkpoint-every", c.checkpoint_every, "steps between checkpoints")
      ->capture_default_str();
  command
      ->add_option("--stop-after", c.stop_after,
                   "stop after this many steps of the schedule (0 = --steps); resume later")
      ->capture_default_str();
  command->add_option("--log-every", c.log_every, "steps between progress lines")
      ->capture_default_str();
}

}  // namespace

void run_train(const stages::TrainConfig& config) {
  stages::validate(config);
  pipeline::ThreadBudget budget(config.threads);
  const stages::TrainSummary summary = stages::run_training(config, std::cout);
  std::cout << "trained steps " << summary.first_step << ".." << summary.last_step << " of "
            << config.steps << " in " << summary.seconds << " s (" << summary.pairs_per_second
            << " pairs/s, " << budget.threads() << " threads), loss " << summary.final_loss << "; ";
  if (summary.weights.empty()) {
    std::cout << "checkpoint in " << config.out << ", continue with --resume\n";
  } else {
    std::cout << "weights written to " << summary.weights << "\n";
  }
}

void add_train_command(CLI::App& app) {
  auto args = std::make_shared<TrainArguments>();
  stages::TrainConfig& c = args->config;
  CLI::App* command = app.add_subcommand(
      "train", "train the network: supervised pretraining, then the I2V and V2V stages");
  command->add_option("--stage", c.stage, "pretrain | i2v | v2v")->required();
  command->add_option("--data", args->data, "training folders, comma-separated")->required();
  std::string kinds;
  for (const std::string& kind : stages::training_data_kinds()) {
    kinds += (kinds.empty() ? "" : "|") + kind;
  }
  command->add_option("--dataset", c.dataset, "kind of the folders: " + kinds)
      ->capture_default_str();
  command->add_option("--out", c.out, "run directory")->required();
  command->add_option("--init", c.init, "initial weights (safetensors) of student and teacher")
      ->check(CLI::ExistingFile);
  command->add_option("--preset", c.preset,
                      "architecture (official|small); default: that of --init, else official");
  command->add_option("--steps", c.steps, "optimizer steps")->capture_default_str();
  command->add_option("--batch", c.batch, "labelled pairs and clips per step")
      ->capture_default_str();
  command->add_option("--clip", c.clip, "frames per clip")->capture_default_str();
  command->add_option("--crop", args->crop, "training crop HxW, px, multiples of 32")
      ->capture_default_str();
  command->add_option("--iters", c.iters, "GRU iterations in training")->capture_default_str();
  command->add_option("--lr", c.lr, "one-cycle peak learning rate")->capture_default_str();
  command->add_option("--momentum", c.momentum, "teacher EMA momentum")->capture_default_str();
  add_ablation_flags(command, *args);
  add_run_options(command, c);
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
    config.augment = !args->no_augment;
    run_train(config);
  });
}

}  // namespace tistsl::tools
