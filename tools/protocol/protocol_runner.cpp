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
#include "tools/protocol/paper_tables.h"
#include "tools/protocol/protocol_data.h"
#include "tools/protocol/protocol_timings.h"
#include "tools/protocol/protocol_training.h"
#include "tools/protocol/synthetic_data.h"
#include "tools/protocol/synthetic_tables.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

// One method's run directories: [fold][test sequence].
using RunDirs = std::vector<std::vector<std::string>>;

// Inference runs of this protocol run by what fixes their output (method, weights, test
// sequence): a method whose weights are the same in every fold (a shared stage, a file, SGBM)
// runs once on a test sequence that the folds share (the synthetic protocol's seeds).
using RunCache = std::map<std::string, std::string>;

std::string method_weights(const ProtocolConfig& c, const ProtocolMethod& m,
                           const ProtocolFold& fold, const WeightsByStage& weights) {
  if (!m.matcher.network() || !names_stage(c, m.weights)) return m.weights;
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
  o.network.matcher = m.matcher;
  o.network.weights = weights;
  o.network.mode = m.mode;
  o.network.iters = m.iters > 0 ? m.iters : c.inference.iters;
  o.network.precision = c.inference.precision;
  o.network.device = c.inference.device;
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

// What every inference run of the protocol shares.
struct RunContext {
  pipeline::StageRegistry& registry;
  ProtocolTimings& timings;
  std::ostream& log;
  RunCache runs;
};

struct MethodRun {
  const ProtocolMethod& method;
  const ProtocolFold& fold;
  std::string weights;  // the file the method's weights name for this fold
};

// Infers (or reuses) one method on one test sequence; returns the run directory.
std::string run_one(const ProtocolConfig& c, const MethodRun& r, TestSet& set,
                    const TestSequence& test, const ProtocolRun& run, RunContext& context) {
  const std::string key =
      r.method.name + "\n" + r.weights + "\n" + set.dataset.root + "\n" + test.name;
  const auto earlier = context.runs.find(key);
  if (earlier != context.runs.end()) {
    context.log << "  " << r.method.name << " on " << test.name << ": same run as "
                << earlier->second << "\n";
    return earlier->second;
  }
  const std::string step = "runs/" + slug(r.method.name) + "/" + r.fold.name + "/" + test.slug;
  const fs::path dir = fs::path(c.out) / step;
  context.runs[key] = dir.string();
  const bool done = fs::exists(dir / "run.json");
  context.log << "  " << r.method.name << " on " << test.name << ": "
              << (done          ? "reusing "
                  : run.dry_run ? "would run into "
                                : "running into ")
              << dir.string() << "\n";
  if (done || run.dry_run) return dir.string();
  stages::StereoSequence& sequence = *set.dataset.sequences[test.index].sequence;
  const WallClock clock;
  run_infer_on(infer_options(c, r.method, r.weights, dir.string()), context.registry, sequence,
               set.dataset.root + " (" + test.name + ")");
  context.timings.record(step, clock.seconds());
  return dir.string();
}

// Infers (or reuses) the method on every test sequence of the fold; returns the run directories.
std::vector<std::string> run_method(const ProtocolConfig& c, const ProtocolMethod& m,
                                    const ProtocolFold& fold, TestSet& set,
                                    const WeightsByStage& weights, const ProtocolRun& run,
                                    RunContext& context) {
  const MethodRun r{m, fold, method_weights(c, m, fold, weights)};
  std::vector<std::string> dirs;
  for (const TestSequence& test : set.sequences) {
    dirs.push_back(run_one(c, r, set, test, run, context));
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
                    {"matcher", stages::matcher_choice_name(m.matcher)},
                    {"weights", m.weights},
                    {"mode", stages::inference_mode_name(m.mode)},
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

void write_method_files(const ProtocolConfig& c, const std::vector<std::string>& folds,
                        const std::vector<stages::EvaluationResult>& pooled, const Evaluated& e) {
  for (std::size_t m = 0; m < c.methods.size(); ++m) {
    stages::write_text_file(
        (fs::path(c.out) / "eval" / (slug(c.methods[m].name) + ".json")).string(), "JSON",
        method_json(c.methods[m], folds, pooled[m], e.results[m]));
  }
}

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
  write_method_files(c, folds, tables.pooled, e);
  const std::string markdown = tables_markdown(tables);
  stages::write_text_file((out / "table.md").string(), "Markdown", markdown);
  stages::write_text_file((out / "table.json").string(), "JSON", tables_json(tables));
  stages::write_text_file((out / "report.html").string(), "HTML", html);
  log << "\n"
      << markdown << "wrote " << (out / "table.md").string() << ", table.json, eval/, "
      << "report.html\n";
}

// The synthetic protocol's Table III layout (synthetic_tables.h) instead of Table I's.
void write_synthetic_outputs(const ProtocolConfig& c, const Evaluated& e,
                             const ProtocolTimings& timings, std::ostream& log) {
  SyntheticTableInput input{&c, {}, e.results, {}, timings.steps()};
  for (const ProtocolFold& fold : e.folds) input.folds.push_back(fold.name);
  for (const RunDirs& method : e.runs) {
    // One run directory for every fold: the weights do not depend on the seed.
    bool same = true;
    for (const std::vector<std::string>& fold : method) same = same && fold == method.front();
    input.same_in_every_fold.push_back(same);
  }
  const SyntheticTables tables = make_synthetic_tables(input);
  std::vector<stages::EvaluationResult> pooled;
  for (const std::vector<stages::EvaluationResult>& method : e.results) {
    pooled.push_back(pooled_result(method, input.folds));
  }
  const fs::path out(c.out);
  write_method_files(c, input.folds, pooled, e);
  const std::string markdown = synthetic_markdown(tables);
  stages::write_text_file((out / "table.md").string(), "Markdown", markdown);
  stages::write_text_file((out / "table.json").string(), "JSON", synthetic_json(tables));
  log << "\n" << markdown << "wrote " << (out / "table.md").string() << ", table.json, eval/\n";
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

// The fold's test set; a dry run of the synthetic protocol plans it before the videos exist.
TestSet test_set(const ProtocolConfig& c, const ProtocolFold& fold, bool dry_run) {
  const bool planned = c.protocol == "synthetic" && dry_run && !fs::exists(fold.test_root);
  return planned ? planned_synthetic_test_set(c) : open_test_set(c, fold);
}

// The config the runner trains with: the synthetic protocol's data written and set.
ProtocolConfig prepare_data(const ProtocolConfig& c, bool dry_run, ProtocolTimings& timings,
                            std::ostream& log) {
  if (c.protocol != "synthetic") return c;
  write_synthetic_data(c, dry_run, timings, log);
  return with_source_videos(c);
}

}  // namespace

void run_protocol(const ProtocolConfig& config, const ProtocolRun& run,
                  pipeline::StageRegistry& registry, std::ostream& log) {
  validate(config);
  if (config.out.empty()) {
    throw std::runtime_error("protocol " + config.protocol + ": --out is required");
  }
  check_method_folders(config);
  Evaluated e;
  e.folds = plan_folds(config);
  check_training_data(config, e.folds);
  ProtocolTimings timings(run.dry_run ? "" : (fs::path(config.out) / "timings.json").string());
  const ProtocolConfig c = prepare_data(config, run.dry_run, timings, log);
  for (const std::string& plugin : c.plugins) pipeline::load_plugin(registry, plugin);
  e.runs.resize(c.methods.size());
  e.results.resize(c.methods.size());
  RunContext context{registry, timings, log, {}};
  for (const ProtocolFold& fold : e.folds) {
    log << "fold " << fold.name << ": " << fold.train_roots.size() << " training "
        << (c.protocol == "synthetic" ? "videos" : "subjects") << ", test " << fold.test_root
        << "\n";
    TestSet set = test_set(c, fold, run.dry_run);
    const WeightsByStage weights = train_fold(c, fold, run.dry_run, timings, log);
    if (!run.dry_run) {
      write_ground_truth(set, (fs::path(c.out) / "ground_truth" / fold.name).string(), log);
    }
    for (std::size_t m = 0; m < c.methods.size(); ++m) {
      const ProtocolMethod& method = c.methods[m];
      e.runs[m].push_back(run_method(c, method, fold, set, weights, run, context));
      if (run.dry_run) continue;
      e.results[m].push_back(evaluate_runs(c, set, e.runs[m].back(),
                                           method.mode == stages::InferenceMode::kBidirectional));
    }
    e.sets.push_back(std::move(set));
  }
  if (run.dry_run) return;
  if (c.protocol == "synthetic") {
    write_synthetic_outputs(c, e, timings, log);
  } else {
    write_outputs(c, run, e, log);
  }
}

}  // namespace tistsl::tools
