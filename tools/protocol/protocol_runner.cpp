#include "tools/protocol/protocol_runner.h"

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "pipeline/plugins.h"
#include "stages/eval/eval_inputs.h"
#include "stages/eval/report.h"
#include "stages/eval/results_text.h"
#include "stages/eval/sequence_pictures.h"
#include "tools/cli/infer_command.h"
#include "tools/cli/train_command.h"
#include "tools/protocol/paper_tables.h"
#include "tools/protocol/protocol_data.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

using WeightsByStage = std::map<std::string, std::string>;

// One method's run directories: [fold][test sequence].
using RunDirs = std::vector<std::vector<std::string>>;

// Index one past the last training stage a method uses (the chain is trained up to there).
std::size_t stages_needed(const ProtocolConfig& c) {
  std::size_t needed = 0;
  for (std::size_t i = 0; i < c.training.stages.size(); ++i) {
    for (const ProtocolMethod& m : c.methods) {
      if (m.matcher == "tis" && m.weights == c.training.stages[i].train.stage) needed = i + 1;
    }
  }
  return needed;
}

// Trains (or reuses) one stage of the chain; returns its weights file.
std::string train_stage(const ProtocolConfig& c, const ProtocolStage& stage,
                        const ProtocolFold& fold, const std::string& init, bool dry_run,
                        std::ostream& log) {
  const std::string& name = stage.train.stage;
  const fs::path dir = fs::path(c.out) / "train" / (stage.shared ? "shared" : fold.name) / name;
  const std::string weights = (dir / "weights.safetensors").string();
  const bool resume = fs::exists(dir / "checkpoint.safetensors");
  if (fs::exists(weights)) {
    log << "  " << name << ": reusing " << weights << "\n";
    return weights;
  }
  log << "  " << name << ": " << (dry_run ? "would train " : "training ") << stage.train.steps
      << " steps into " << dir.string() << (resume ? " (resuming)" : "")
      << (init.empty() ? ", random initialisation" : ", from " + init) << "\n";
  if (dry_run) return weights;
  stages::TrainConfig config = stage.train;
  config.out = dir.string();
  config.init = init;
  if (init.empty() && !c.training.preset.empty()) config.preset = c.training.preset;
  if (config.data.empty()) config.data = fold.train_roots;
  config.resume = resume;
  run_train(config);  // tools/cli/train_command.h: the thread budget, then stages::run_training
  if (!fs::exists(weights)) {
    throw std::runtime_error("training '" + dir.string() + "': ended without weights.safetensors");
  }
  return weights;
}

// The weights of every stage the methods use for `fold`: given, reused or trained.
WeightsByStage train_fold(const ProtocolConfig& c, const ProtocolFold& fold, bool dry_run,
                          std::ostream& log) {
  WeightsByStage weights;
  std::string previous = c.training.init;
  for (std::size_t i = 0; i < stages_needed(c); ++i) {
    const ProtocolStage& stage = c.training.stages[i];
    const std::string given = given_weights(c, fold.name, stage.train.stage);
    if (!given.empty()) {
      log << "  " << stage.train.stage << ": given weights " << given << "\n";
      previous = given;
    } else {
      previous = train_stage(c, stage, fold, previous, dry_run, log);
    }
    weights[stage.train.stage] = previous;
  }
  for (const GivenWeights& w : c.weights) {
    if (w.fold == fold.name && !weights.count(w.stage)) weights[w.stage] = w.path;
  }
  return weights;
}

std::string method_weights(const ProtocolMethod& m, const ProtocolFold& fold,
                           const WeightsByStage& weights) {
  if (m.matcher != "tis" || !is_stage_name(m.weights)) return m.weights;
  const auto it = weights.find(m.weights);
  if (it == weights.end()) {
    throw std::runtime_error("method '" + m.name + "': fold " + fold.name +
                             " has no weights for stage '" + m.weights +
                             "' (train it or give weights." + fold.name + "." + m.weights + ")");
  }
  return it->second;
}

InferOptions infer_options(const ProtocolConfig& c, const ProtocolMethod& m,
                           const std::string& weights, const std::string& out) {
  InferOptions o;
  o.source = "dataset";
  o.out = out;
  o.matcher = m.matcher;
  o.weights = weights;
  o.mode = m.mode;
  o.iters = m.iters > 0 ? m.iters : c.inference.iters;
  o.precision = c.inference.precision;
  o.device = c.inference.device;
  o.threads = c.inference.threads;
  o.post = m.post;
  o.transforms = m.transforms;
  o.settings = m.settings;
  o.window = c.inference.window;
  o.eps = c.inference.eps;
  o.tau = c.inference.tau;
  o.no_vis = true;
  o.no_video = true;
  return o;
}

// Infers (or reuses) the method on every test sequence of the fold; returns the run directories.
std::vector<std::string> run_method(const ProtocolConfig& c, const ProtocolMethod& m,
                                    const ProtocolFold& fold, TestSet& set,
                                    const WeightsByStage& weights, bool dry_run,
                                    pipeline::StageRegistry& registry, std::ostream& log) {
  std::vector<std::string> dirs;
  const std::string weights_file = method_weights(m, fold, weights);
  for (const TestSequence& test : set.sequences) {
    const fs::path dir = fs::path(c.out) / "runs" / slug(m.name) / fold.name / test.slug;
    dirs.push_back(dir.string());
    const bool done = fs::exists(dir / "run.json");
    log << "  " << m.name << " on " << test.name << ": "
        << (done      ? "reusing "
            : dry_run ? "would run into "
                      : "running into ")
        << dir.string() << "\n";
    if (done || dry_run) continue;
    stages::StereoSequence& sequence = *set.dataset.sequences[test.index].sequence;
    run_infer_on(infer_options(c, m, weights_file, dir.string()), registry, sequence,
                 set.dataset.root + " (" + test.name + ")");
  }
  return dirs;
}

// Profiles, error maps and curves of every method on the fold's first test sequence.
stages::ReportSection fold_section(const ProtocolConfig& c, const std::string& fold, TestSet& set,
                                   const std::vector<RunDirs>& runs, std::size_t f,
                                   const std::vector<std::vector<stages::EvaluationResult>>& res) {
  const TestSequence& test = set.sequences.front();
  std::vector<std::string> names;
  std::vector<const stages::SequenceMetrics*> metrics;
  for (std::size_t m = 0; m < c.methods.size(); ++m) {
    names.push_back(c.methods[m].name);
    metrics.push_back(&res[m][f].sequences.front());
  }
  stages::SequencePictures pictures(fold + "/" + test.name, names, test.frames.size());
  stages::StereoSequence& sequence = *set.dataset.sequences[test.index].sequence;
  for (std::size_t i = 0; i < test.frames.size(); ++i) {
    std::vector<cv::Mat> predictions;
    for (const RunDirs& method : runs) {
      const fs::path path = fs::path(method[f].front()) / "disparity" / (test.frames[i] + ".pfm");
      predictions.push_back(stages::read_disparity_file(path.string()));
    }
    pictures.add_frame(sequence.read(i).left, predictions,
                       stages::read_disparity_file(test.ground_truths[i]));
  }
  return pictures.section(metrics);
}

std::string method_json(const ProtocolMethod& m, const std::vector<std::string>& folds,
                        const stages::EvaluationResult& pooled,
                        const std::vector<stages::EvaluationResult>& per_fold) {
  nlohmann::json json = nlohmann::json::parse(stages::metrics_json(pooled));
  json["method"] = {{"name", m.name},
                    {"matcher", m.matcher},
                    {"weights", m.weights},
                    {"mode", m.mode},
                    {"post", m.post}};
  for (std::size_t f = 0; f < folds.size(); ++f) {
    json["folds"][folds[f]] = nlohmann::json::parse(stages::metrics_json(per_fold[f]));
  }
  return json.dump(1) + "\n";
}

struct Evaluated {
  std::vector<ProtocolFold> folds;
  std::vector<TestSet> sets;                                   // [fold]
  std::vector<RunDirs> runs;                                   // [method]
  std::vector<std::vector<stages::EvaluationResult>> results;  // [method][fold]
};

// Every output is rendered in memory first, then written, so a failure leaves none half done.
void write_outputs(const ProtocolConfig& c, const ProtocolRun& run, Evaluated& e,
                   std::ostream& log) {
  std::vector<std::string> folds, names;
  for (const ProtocolFold& fold : e.folds) folds.push_back(fold.name);
  for (const ProtocolMethod& m : c.methods) names.push_back(m.name);
  const ProtocolTables tables = make_tables(c.protocol, folds, names, e.results);
  stages::ReportPage page;
  page.title = "tistsl protocol " + c.protocol;
  page.command = run.command;
  for (std::size_t m = 0; m < names.size(); ++m)
    page.methods.push_back({names[m], &tables.pooled[m]});
  if (!tables.by_frames.empty()) page.comparison = &tables.by_frames.front();
  for (std::size_t f = 0; f < folds.size(); ++f) {
    page.sections.push_back(fold_section(c, folds[f], e.sets[f], e.runs, f, e.results));
  }
  const std::string html = stages::render_report_html(page);
  const fs::path out(c.out);
  for (std::size_t m = 0; m < names.size(); ++m) {
    stages::write_text_file((out / "eval" / (slug(names[m]) + ".json")).string(), "JSON",
                            method_json(c.methods[m], folds, tables.pooled[m], e.results[m]));
  }
  const std::string markdown = tables_markdown(tables);
  stages::write_text_file((out / "table.md").string(), "Markdown", markdown);
  stages::write_text_file((out / "table.json").string(), "JSON", tables_json(tables));
  stages::write_text_file((out / "report.html").string(), "HTML", html);
  log << "\n"
      << markdown << "wrote " << (out / "table.md").string() << ", table.json, eval/, "
      << "report.html\n";
}

// A stage without data of its own trains on the fold's SCARED subjects.
void check_training_data(const ProtocolConfig& c) {
  for (std::size_t i = 0; i < stages_needed(c); ++i) {
    const stages::TrainConfig& t = c.training.stages[i].train;
    if (t.data.empty() && t.dataset != "scared" && t.dataset != "auto") {
      throw std::runtime_error("config '" + c.source + "': key 'training.stages[" +
                               std::to_string(i) + "].data' is empty but dataset is '" + t.dataset +
                               "': give its data (--pretrain-data DIR for the pretrain stage), or "
                               "--init weights without that stage");
    }
  }
}

void check_method_folders(const ProtocolConfig& c) {
  std::set<std::string> slugs;
  for (const ProtocolMethod& m : c.methods) {
    if (!slugs.insert(slug(m.name)).second) {
      throw std::runtime_error("config '" + c.source + "': method names '" + m.name +
                               "' and another give the same folder name '" + slug(m.name) + "'");
    }
  }
}

}  // namespace

void run_protocol(const ProtocolConfig& c, const ProtocolRun& run,
                  pipeline::StageRegistry& registry, std::ostream& log) {
  validate(c);
  if (c.out.empty()) throw std::runtime_error("protocol " + c.protocol + ": --out is required");
  check_method_folders(c);
  check_training_data(c);
  for (const std::string& plugin : c.plugins) pipeline::load_plugin(registry, plugin);
  Evaluated e;
  e.folds = plan_folds(c);
  e.runs.resize(c.methods.size());
  e.results.resize(c.methods.size());
  for (const ProtocolFold& fold : e.folds) {
    log << "fold " << fold.name << ": " << fold.train_roots.size() << " training subjects, test "
        << fold.test_root << "\n";
    TestSet set = open_test_set(c, fold);
    const WeightsByStage weights = train_fold(c, fold, run.dry_run, log);
    if (!run.dry_run) {
      write_ground_truth(set, (fs::path(c.out) / "ground_truth" / fold.name).string(), log);
    }
    for (std::size_t m = 0; m < c.methods.size(); ++m) {
      e.runs[m].push_back(
          run_method(c, c.methods[m], fold, set, weights, run.dry_run, registry, log));
      if (!run.dry_run) e.results[m].push_back(evaluate_runs(c, set, e.runs[m].back()));
    }
    e.sets.push_back(std::move(set));
  }
  if (!run.dry_run) write_outputs(c, run, e, log);
}

}  // namespace tistsl::tools
