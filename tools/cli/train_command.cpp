#include "tools/cli/train_command.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pipeline/thread_budget.h"
#include "pipeline/v2v_training_graph.h"
#include "stages/training/train_run.h"
#include "stages/training/training_data.h"
#include "tools/cli/train_launcher.h"

namespace tistsl::tools {

namespace {

struct TrainArguments {
  stages::TrainConfig config;
  std::string data;  // comma-separated folders
  std::string crop = "256x320";
  bool no_augment = false;
  int nproc = 0;  // > 0: start this many local data-parallel ranks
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
  command->add_flag("--frame-augment", c.frame_augment,
                    "clips: the student's colour jitter and eraser drawn per frame, not per clip");
  command->add_flag("--keyframe-clips", c.keyframe_clips,
                    "also train the student's clip mode on clips ending at a labelled frame, "
                    "against its ground truth (not in the paper)");
  command->add_flag("--full-frame-teacher", c.full_frame_teacher,
                    "the teacher predicts whole frames and its pseudo labels are cut to the "
                    "student's crop (not in the paper)");
  command->add_flag("--update-bn-statistics", c.update_bn_statistics,
                    "i2v/v2v: let BatchNorm3d's running statistics follow the student's batches, "
                    "as IGEV's training does (default: held at those of --init)");
}

void add_distributed_options(CLI::App* command, TrainArguments& args) {
  stages::TrainConfig& c = args.config;
  command->add_option("--world-size", c.world_size, "data-parallel processes training together")
      ->capture_default_str();
  command->add_option("--rank", c.rank, "this process, 0..world-size-1 (rank 0 writes the files)")
      ->capture_default_str();
  command->add_option("--dist-store", c.dist_store,
                      "where the ranks meet: file:PATH or tcp:HOST:PORT (rank 0 serves it)");
  command->add_option("--dist-timeout", c.dist_timeout, "s to wait for the ranks, per collective")
      ->capture_default_str();
  command->add_flag("--float64", c.float64,
                    "train in float64 (slow): to check the arithmetic, e.g. that --nproc 2 "
                    "trains as one process with the combined batch");
  command->add_option("--nproc", args.nproc,
                      "start this many local data-parallel ranks, each with --batch samples");
}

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
  command
      ->add_option("--engine", c.engine,
                   "v2v step loop: graph (teacher FVP and BVP in parallel) | sequential")
      ->capture_default_str();
  command
      ->add_option("--clips-in-flight", c.clips_in_flight,
                   "graph engine: clips drawn ahead of the step that finishes")
      ->capture_default_str();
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
  command->add_option("--weight-decay", c.weight_decay, "AdamW weight decay")
      ->capture_default_str();
  command
      ->add_option("--fusion-lr-scale", c.fusion_lr_scale,
                   "learning rate of the temporal fusion, times --lr (it starts at identity)")
      ->capture_default_str();
  command->add_option("--warm-start", c.warm_start,
                      "FVP/BVP: share of the neighbour's final disparity in each frame's starting "
                      "disparity, 0..1 (not in the paper; default: that of --init, else 0)");
  command->add_option("--temporal-filter", c.temporal_filter,
                      "FVP/BVP: weight of the neighbour's filtered output in each frame's output "
                      "where the two agree, 0..1 (not in the paper; default: that of --init, "
                      "else 0)");
  command->add_option("--temporal-filter-px", c.temporal_filter_px,
                      "FVP/BVP: the difference, px, at which the temporal filter's weight falls "
                      "to exp(-1/2) of --temporal-filter (default: that of --init, else 1)");
  add_ablation_flags(command, *args);
  add_run_options(command, c);
  add_distributed_options(command, *args);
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
    if (args->nproc > 0) {
      launch_ranks(config, args->nproc);
    } else {
      run_train(config);
    }
  });
}

}  // namespace tistsl::tools
