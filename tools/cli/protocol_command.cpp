#include "tools/cli/protocol_command.h"

#include <cstdint>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/network/device_choice.h"
#include "tools/protocol/protocol_config.h"
#include "tools/protocol/protocol_runner.h"

namespace tistsl::tools {

namespace {

// Command line values; each one given replaces the config's.
struct ProtocolFlags {
  std::string config, root, train_root, out, init, pretrain_dataset;
  std::optional<stages::DeviceChoice> device;
  std::vector<int> folds, subjects;
  std::vector<uint64_t> seeds;
  std::size_t test_frames = 0;
  int threads = -1;
  double baseline_mm = -1.0;
  std::vector<std::string> plugins, pretrain_data, exclude;
  bool dry_run = false;
};

void set_pretrain_data(const ProtocolFlags& f, ProtocolConfig& c) {
  if (c.training.stages.empty() || c.training.stages.front().train.stage != "pretrain") {
    throw std::invalid_argument("--pretrain-data: the config's training chain (" + c.source +
                                ") does not start with a pretrain stage");
  }
  ProtocolStage& stage = c.training.stages.front();
  stage.train.data = f.pretrain_data;
  if (!f.pretrain_dataset.empty()) stage.train.dataset = f.pretrain_dataset;
  stage.shared = true;
}

void apply_flags(const ProtocolFlags& f, ProtocolConfig& c) {
  if (!f.root.empty()) c.root = f.root;
  if (!f.train_root.empty()) c.train_root = f.train_root;
  if (!f.out.empty()) c.out = f.out;
  if (!f.folds.empty()) c.folds = f.folds;
  if (!f.subjects.empty()) c.subjects = f.subjects;
  if (!f.seeds.empty()) c.training.seeds = f.seeds;
  if (f.test_frames > 0) c.test_frames = f.test_frames;
  if (f.baseline_mm >= 0) c.hamlyn_baseline_mm = f.baseline_mm;
  if (!f.init.empty()) c.training.init = f.init;
  c.plugins.insert(c.plugins.end(), f.plugins.begin(), f.plugins.end());
  c.exclude_sequences.insert(c.exclude_sequences.end(), f.exclude.begin(), f.exclude.end());
  if (!f.pretrain_data.empty()) set_pretrain_data(f, c);
  for (ProtocolStage& stage : c.training.stages) {
    if (f.threads >= 0) stage.train.threads = f.threads;
    if (f.device) stage.train.device = stages::device_choice_name(*f.device);
  }
  if (f.threads >= 0) c.inference.threads = f.threads;
  if (f.device) c.inference.device = *f.device;
}

std::string command_line(const std::string& protocol, const ProtocolFlags& f) {
  std::string line = "tistsl protocol " + protocol + " --config " + f.config;
  for (const auto& [flag, value] : {std::pair<const char*, const std::string*>{"--root", &f.root},
                                    {"--train-root", &f.train_root},
                                    {"--out", &f.out}}) {
    if (!value->empty()) line += std::string(" ") + flag + " " + *value;
  }
  return line;
}

void run(const std::string& protocol, const ProtocolFlags& f, pipeline::StageRegistry& registry) {
  ProtocolConfig config = read_protocol_config(f.config);
  if (config.protocol != protocol) {
    throw std::invalid_argument("config '" + f.config + "': key 'protocol' is '" + config.protocol +
                                "', but the command is `protocol " + protocol + "`");
  }
  apply_flags(f, config);
  run_protocol(config, {f.dry_run, command_line(protocol, f)}, registry, std::cout);
}

void add_common(CLI::App* c, ProtocolFlags& f) {
  c->add_option("--config", f.config, "protocol config (configs/protocol_*.json)")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--out", f.out, "output folder (default: the config's out)");
  c->add_option("--test-frames", f.test_frames, "first N frames of every test video");
  c->add_option("--threads", f.threads, "threads of training and inference (0 = all cores)");
  c->add_option_function<std::string>(
      "--device", [&f](const std::string& text) { f.device = stages::parse_device_choice(text); },
      "cpu | cuda | cuda:N, training and inference");
  c->add_option("--plugin", f.plugins, "stage plugin (shared library); repeatable");
  c->add_option("--init", f.init,
                "training.init: the weights that stages from \"init\" start from");
  c->add_option("--pretrain-data", f.pretrain_data,
                "data of the pretrain stage (trained once for all folds); repeatable");
  c->add_option("--pretrain-dataset", f.pretrain_dataset, "kind of --pretrain-data (sceneflow)");
  c->add_flag("--dry-run", f.dry_run, "print the plan (data, folds, training, runs) and stop");
}

void add_subjects(CLI::App* c, ProtocolFlags& f) {
  c->add_option("--subjects", f.subjects, "SCARED subjects (dataset_N), comma-separated")
      ->delimiter(',');
}

}  // namespace

void add_protocol_command(CLI::App& app, pipeline::StageRegistry& registry) {
  CLI::App* protocol = app.add_subcommand("protocol", "the paper's evaluation protocols");
  protocol->require_subcommand(1);
  auto scared = std::make_shared<ProtocolFlags>();
  CLI::App* s = protocol->add_subcommand(
      "scared", "SCARED 5-fold leave-one-subject-out cross-validation (paper Table I, left)");
  add_common(s, *scared);
  add_subjects(s, *scared);
  s->add_option("--root", scared->root, "SCARED release (dataset_N/keyframe_M folders)");
  s->add_option("--folds", scared->folds, "held-out subjects to run, comma-separated (all)")
      ->delimiter(',');
  s->callback([scared, &registry] { run("scared", *scared, registry); });
  auto hamlyn = std::make_shared<ProtocolFlags>();
  CLI::App* h = protocol->add_subcommand(
      "hamlyn", "train on the SCARED subjects, test on Hamlyn (paper Table I, right)");
  add_common(h, *hamlyn);
  add_subjects(h, *hamlyn);
  h->add_option("--root", hamlyn->root, "rectified Hamlyn release (rectifiedXX folders)");
  h->add_option("--train-root", hamlyn->train_root, "SCARED release to train on");
  h->add_option("--exclude", hamlyn->exclude, "Hamlyn sequence to leave out; repeatable");
  h->add_option("--baseline-mm", hamlyn->baseline_mm, "Hamlyn stereo baseline, mm");
  h->callback([hamlyn, &registry] { run("hamlyn", *hamlyn, registry); });
  auto synthetic = std::make_shared<ProtocolFlags>();
  CLI::App* y = protocol->add_subcommand(
      "synthetic",
      "paper Table III rows (P, I2V and V2V ablations) on generated source / target video");
  add_common(y, *synthetic);
  y->add_option("--seeds", synthetic->seeds, "training seeds (one fold each), comma-separated")
      ->delimiter(',');
  y->callback([synthetic, &registry] { run("synthetic", *synthetic, registry); });
}

}  // namespace tistsl::tools
