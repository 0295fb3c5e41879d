#include "tools/protocol/protocol_training.h"

#include <filesystem>
#include <stdexcept>

#include "tools/cli/train_command.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

std::size_t stage_index(const ProtocolConfig& c, const std::string& name) {
  for (std::size_t i = 0; i < c.training.stages.size(); ++i) {
    if (c.training.stages[i].name == name) return i;
  }
  return c.training.stages.size();
}

std::string label(const ProtocolStage& stage) {
  return stage.name == stage.train.stage ? stage.name : stage.name + " (" + stage.train.stage + ")";
}

// Trains (or reuses) one stage; returns the file of the model it hands on (ProtocolStage::
// student_model). weights.safetensors, written last, marks a finished run.
std::string train_stage(const ProtocolConfig& c, const ProtocolStage& stage,
                        const ProtocolFold& fold, const std::string& init, bool dry_run,
                        ProtocolTimings& timings, std::ostream& log) {
  const std::string folder = stage.shared ? "shared" : fold.name;
  const fs::path dir = fs::path(c.out) / "train" / folder / stage.name;
  const std::string weights = (dir / "weights.safetensors").string();
  const std::string model = stage.student_model ? (dir / "student.safetensors").string() : weights;
  const bool resume = fs::exists(dir / "checkpoint.safetensors");
  if (fs::exists(weights)) {
    log << "  " << label(stage) << ": reusing " << model << "\n";
    return model;
  }
  stages::TrainConfig config = stage.train;
  if (!stage.shared && fold.seed) config.seed = *fold.seed;
  log << "  " << label(stage) << ": " << (dry_run ? "would train " : "training ")
      << stage.train.steps << " steps into " << dir.string() << (resume ? " (resuming)" : "")
      << (init.empty() ? ", random initialisation" : ", from " + init)
      << (fold.seed && !stage.shared ? ", seed " + std::to_string(config.seed) : "") << "\n";
  if (dry_run) return model;
  config.out = dir.string();
  config.init = init;
  if (init.empty() && !c.training.preset.empty()) config.preset = c.training.preset;
  if (config.data.empty()) config.data = fold.train_roots;
  config.resume = resume;
  const WallClock clock;
  run_train(config);  // tools/cli/train_command.h: the thread budget, then stages::run_training
  if (!fs::exists(weights)) {
    throw std::runtime_error("training '" + dir.string() + "': ended without weights.safetensors");
  }
  timings.record("train/" + folder + "/" + stage.name, clock.seconds());
  return model;
}

}  // namespace

std::vector<bool> stages_needed(const ProtocolConfig& c, const std::string& fold) {
  const std::size_t n = c.training.stages.size();
  std::vector<bool> needed(n, false);
  for (const ProtocolMethod& m : c.methods) {
    const std::size_t i = stage_index(c, m.weights);
    if (m.matcher.network() && i < n) needed[i] = true;
  }
  // `from` always names an earlier stage, so one pass backwards reaches every ancestor; given
  // weights cut the chain there.
  for (std::size_t i = n; i-- > 0;) {
    const ProtocolStage& stage = c.training.stages[i];
    if (!needed[i] || stage.from == "init" || !given_weights(c, fold, stage.name).empty()) continue;
    needed[stage_index(c, stage.from)] = true;
  }
  return needed;
}

WeightsByStage train_fold(const ProtocolConfig& c, const ProtocolFold& fold, bool dry_run,
                          ProtocolTimings& timings, std::ostream& log) {
  WeightsByStage weights;
  const std::vector<bool> needed = stages_needed(c, fold.name);
  for (std::size_t i = 0; i < needed.size(); ++i) {
    if (!needed[i]) continue;
    const ProtocolStage& stage = c.training.stages[i];
    const std::string given = given_weights(c, fold.name, stage.name);
    if (!given.empty()) {
      log << "  " << label(stage) << ": given weights " << given << "\n";
      weights[stage.name] = given;
      continue;
    }
    const std::string init = stage.from == "init" ? c.training.init : weights.at(stage.from);
    weights[stage.name] = train_stage(c, stage, fold, init, dry_run, timings, log);
  }
  for (const GivenWeights& w : c.weights) {
    if ((w.fold == fold.name || w.fold == "all") && !weights.count(w.stage)) {
      weights[w.stage] = given_weights(c, fold.name, w.stage);
    }
  }
  return weights;
}

void check_training_data(const ProtocolConfig& c, const std::vector<ProtocolFold>& folds) {
  // The folds' own data: SCARED subjects, or the synthetic protocol's video directories.
  const bool videos = c.protocol == "synthetic";
  for (std::size_t i = 0; i < c.training.stages.size(); ++i) {
    const stages::TrainConfig& t = c.training.stages[i].train;
    bool needed = false;
    for (const ProtocolFold& fold : folds) needed = needed || stages_needed(c, fold.name)[i];
    // Before hours of data generation and training, not after.
    const bool from_init = c.training.stages[i].from == "init" && !c.training.init.empty();
    if (needed && from_init && !fs::is_regular_file(c.training.init)) {
      throw std::runtime_error("config '" + c.source + "': key 'training.init' names '" +
                               c.training.init +
                               "', which is not a file (relative paths start from the current "
                               "folder)");
    }
    const bool fits = t.dataset == "auto" || t.dataset == (videos ? "directory" : "scared");
    if (!needed || !t.data.empty() || fits) continue;
    throw std::runtime_error("config '" + c.source + "': key 'training.stages[" +
                             std::to_string(i) + "].data' is empty but dataset is '" + t.dataset +
                             "': give its data (--pretrain-data DIR for the pretrain stage), or "
                             "--init weights without that stage");
  }
}

}  // namespace tistsl::tools
