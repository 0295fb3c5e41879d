// table.md and table.json of the synthetic protocol (declared in synthetic_tables.h).
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tools/protocol/synthetic_config.h"
#include "tools/protocol/synthetic_tables.h"

namespace tistsl::tools {

namespace {

using nlohmann::json;

constexpr std::array<std::size_t, 4> kTableThreeKeys = {2, 3, 4, 0};  // TEPE, δt 3px, TEPE_r, EPE
constexpr std::array<std::size_t, 6> kAllKeys = {2, 3, 4, 5, 0, 1};   // the paper's order
const char* const kHeaders[] = {"EPE (px)",   "δ 3px (%)", "TEPE (px)",
                                "δt 3px (%)", "TEPE_r",    "δt 100% (%)"};
const char* const kConfidenceHeaders[] = {"AUROC (1 - W, error > 1 px)", "mean W", "W < 0.5 (%)",
                                          "error > 1 px (%)"};

std::string mean_std(const SeedSpread& s) {
  return format_value(s.mean) + (std::isfinite(s.std) ? " ± " + format_value(s.std) : "");
}

std::string with_range(const SeedSpread& s) {
  if (!std::isfinite(s.min) || s.per_seed.size() < 2) return mean_std(s);
  return mean_std(s) + " [" + format_value(s.min) + ", " + format_value(s.max) + "]";
}

std::string seeds_text(const std::vector<uint64_t>& seeds) {
  std::string text;
  for (uint64_t s : seeds) text += (text.empty() ? "" : ", ") + std::to_string(s);
  return text.empty() ? "none" : text;
}

std::string row_label(const SyntheticTables& t, std::size_t m) {
  return t.cells[m].row + (t.input.same_in_every_fold[m] ? "*" : "");
}

std::string mark(bool on) { return on ? "✓" : "✗"; }

// Stage, from, Vid, FVP, ST-CFM of a row, as Table III shows them.
std::string stage_columns(const ProtocolConfig& c, const ProtocolMethod& m) {
  const ProtocolStage* stage = m.matcher.network() ? find_stage(c, m.weights) : nullptr;
  if (stage == nullptr)
    return m.matcher.network() ? "| file | - | - | - | - |" : "| - | - | - | - | - |";
  const stages::TrainConfig& t = stage->train;
  if (t.stage == "pretrain") return "| pretrain | " + stage->from + " | - | - | - |";
  const bool video = t.stage == "v2v" || !t.no_video;
  return "| " + t.stage + " | " + stage->from + " | " + mark(video) + " | " +
         mark(video && !t.no_fvp) + " | " + mark(t.stage == "v2v" && !t.no_stcfm) + " |";
}

void data_block(std::ostringstream& out, const SyntheticTables& t) {
  const ProtocolConfig& c = *t.input.config;
  const ProtocolSynthetic& s = c.synthetic;
  out << "# Synthetic protocol (paper Table III rows)\n\nGenerated " << s.width << "x" << s.height
      << " videos: " << s.source.seeds.size() << " " << s.source.domain << "-domain ("
      << s.source.frames << " frames, every frame labelled; seeds " << seeds_text(s.source.seeds)
      << ") for pretraining, " << s.train.seeds.size() << " " << s.train.domain
      << "-domain training videos (" << s.train.frames << " frames, frame 0 labelled; seeds "
      << seeds_text(s.train.seeds) << "), " << s.test.seeds.size() << " held-out " << s.test.domain
      << "-domain videos (" << s.test.frames << " frames, every frame labelled; seeds "
      << seeds_text(s.test.seeds) << "). Training seeds: " << seeds_text(c.training.seeds)
      << ". A value is the mean over the held-out videos for one training seed, then mean ± std "
         "[min, max] over the seeds; lower is better except AUROC. Rows:";
  for (const std::string& row : table_rows(c)) {
    const TableThreeRow* r = find_table_three_row(row);
    if (r != nullptr) out << " " << r->name << " = " << r->description << ";";
  }
  out << " SGBM = OpenCV's semi-global matching. Rows marked * have weights that do not depend on "
         "the training seed: one run serves every seed, so their spread is 0.\n\n";
}

void table_three(std::ostringstream& out, const SyntheticTables& t) {
  const ProtocolConfig& c = *t.input.config;
  out << "## Table III (FVP output)\n\nR1..R5 are the paper's rows 1, 3, 2, 4, 5 (its row 2 trains "
         "on video without FVP, here R3).\n\n| Row | Stage | from | Vid | FVP | ST-CFM |";
  for (std::size_t key : kTableThreeKeys) out << " " << kHeaders[key] << " |";
  out << "\n| --- | --- | --- | :-: | :-: | :-: | ---: | ---: | ---: | ---: |\n";
  for (const std::string& row : table_rows(c)) {
    const std::size_t m = find_method(c, row, stages::InferenceMode::kForward);
    if (m == c.methods.size()) continue;
    out << "| " << row_label(t, m) << " " << stage_columns(c, c.methods[m]);
    for (std::size_t key : kTableThreeKeys)
      out << " " << with_range(t.cells[m].metrics[key]) << " |";
    out << "\n";
  }
  out << "\n## Every row and mode (mean ± std over seeds)\n\n| Row | Mode |";
  for (std::size_t key : kAllKeys) out << " " << kHeaders[key] << " |";
  out << "\n| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (std::size_t m = 0; m < t.cells.size(); ++m) {
    const SyntheticCell& cell = t.cells[m];
    out << "| " << row_label(t, m) << " | " << cell.mode << " |";
    for (std::size_t key : kAllKeys) out << " " << mean_std(cell.metrics[key]) << " |";
    out << "\n";
  }
  out << "\n";
}

void st_cfm_table(std::ostringstream& out, const SyntheticTables& t) {
  out << "## ST-CFM statistics (bidirectional output)\n\n| Row |";
  for (const char* header : kConfidenceHeaders) out << " " << header << " |";
  out << "\n| --- | ---: | ---: | ---: | ---: |\n";
  for (std::size_t m = 0; m < t.cells.size(); ++m) {
    const SyntheticCell& cell = t.cells[m];
    if (!cell.has_confidence) continue;
    out << "| " << row_label(t, m) << " | " << with_range(cell.confidence[0]) << " |";
    for (std::size_t key = 1; key < cell.confidence.size(); ++key) {
      out << " " << mean_std(cell.confidence[key]) << " |";
    }
    out << "\n";
  }
  out << "\n";
}

std::string p_values(const stages::MetricComparison& k) {
  const auto p = [](const std::optional<stages::SignificanceTest>& test) {
    return test ? format_value(test->p_value, "%.3g") : "-";
  };
  return p(k.t_test) + " / " + p(k.wilcoxon);
}

void comparison_table(std::ostringstream& out, const SyntheticTables& t) {
  out << "## Paired tests over (seed, held-out video)\n\nA against B, two-sided p-values of the "
         "paired t-test / Wilcoxon signed-rank test (FVP output unless the label says).\n\n"
         "| Comparison | A | B | pairs | EPE A / B | EPE p | TEPE A / B | TEPE p |\n"
         "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |\n";
  for (const SyntheticComparison& c : t.comparisons) {
    const stages::MetricComparison &epe = c.test.metrics[0], &tepe = c.test.metrics[2];
    out << "| " << c.label << " | " << c.test.name_a << " | " << c.test.name_b << " | " << epe.pairs
        << " | " << format_value(epe.mean_a) << " / " << format_value(epe.mean_b) << " | "
        << p_values(epe) << " | " << format_value(tepe.mean_a) << " / " << format_value(tepe.mean_b)
        << " | " << p_values(tepe) << " |\n";
  }
  out << "\n";
}

void expectations_block(std::ostringstream& out, const SyntheticTables& t) {
  out << "## Expectations (from the paper's Table III), checked on these numbers\n\n";
  for (const Expectation& e : t.expectations) {
    const char* verdict = !e.holds ? "undetermined" : *e.holds ? "yes" : "no";
    out << "- **" << verdict << "**: " << e.statement << " (" << e.evidence << ")\n";
  }
  out << "\n";
}

void timings_block(std::ostringstream& out, const SyntheticTables& t) {
  out << "## Timings (wall clock)\n\n| Step | s | |\n| --- | ---: | --- |\n";
  double data = 0, train = 0, runs = 0;
  for (const StepTiming& s : t.input.timings) {
    out << "| " << s.step << " | " << format_value(s.wall_s, "%.1f") << " | "
        << (s.this_run ? "" : "earlier run") << " |\n";
    const std::string kind = s.step.substr(0, s.step.find('/'));
    (kind == "data" ? data : kind == "train" ? train : runs) += s.wall_s;
  }
  out << "\nTotal " << format_value(data + train + runs, "%.1f") << " s: data "
      << format_value(data, "%.1f") << " s, training " << format_value(train, "%.1f")
      << " s, inference " << format_value(runs, "%.1f") << " s.\n";
}

json value_json(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json spread_json(const SeedSpread& s, const std::vector<std::string>& folds) {
  json per_seed = json::object();
  for (std::size_t f = 0; f < folds.size(); ++f) per_seed[folds[f]] = value_json(s.per_seed[f]);
  return {{"per_seed", per_seed},
          {"mean", value_json(s.mean)},
          {"std", value_json(s.std)},
          {"min", value_json(s.min)},
          {"max", value_json(s.max)}};
}

// Every (seed, held-out video) value of one method: {"FOLD/SEQUENCE": {key: value}}.
json sequences_json(const std::vector<stages::EvaluationResult>& folds,
                    const std::vector<std::string>& names) {
  json out = json::object();
  for (std::size_t f = 0; f < folds.size(); ++f) {
    for (const stages::SequenceMetrics& s : folds[f].sequences) {
      json values = json::object();
      for (std::size_t key = 0; key < stages::metric_keys().size(); ++key) {
        values[stages::metric_keys()[key]] = value_json(stages::metric_value(s.values, key));
      }
      for (std::size_t key = 0; folds[f].has_confidence && key < stages::confidence_keys().size();
           ++key) {
        values[stages::confidence_keys()[key]] =
            value_json(stages::confidence_value(s.confidence, key));
      }
      out[names[f] + "/" + s.name] = values;
    }
  }
  return out;
}

json split_json(const SyntheticSplit& s, bool every_frame) {
  return {{"domain", s.domain},
          {"frames", s.frames},
          {"seeds", s.seeds},
          {"labels", every_frame ? "every frame" : "frame 0"}};
}

json stages_json(const ProtocolConfig& c) {
  json out = json::object();
  for (const ProtocolStage& s : c.training.stages) {
    const stages::TrainConfig& t = s.train;
    out[s.name] = {{"stage", t.stage},
                   {"from", s.from},
                   {"shared", s.shared},
                   {"steps", t.steps},
                   {"lr", t.lr},
                   {"batch", t.batch},
                   {"clip", t.clip},
                   {"crop", std::to_string(t.crop_height) + "x" + std::to_string(t.crop_width)},
                   {"iters", t.iters},
                   {"no_video", t.no_video},
                   {"no_fvp", t.no_fvp},
                   {"no_stcfm", t.no_stcfm},
                   {"fusion_lr_scale", t.fusion_lr_scale},
                   {"augment", t.augment},
                   {"frame_augment", t.frame_augment},
                   {"keyframe_clips", t.keyframe_clips},
                   {"full_frame_teacher", t.full_frame_teacher},
                   {"update_bn_statistics", t.update_bn_statistics}};
  }
  return out;
}

json comparisons_json(const SyntheticTables& t) {
  json list = json::array();
  for (const SyntheticComparison& c : t.comparisons) {
    json entry = {{"label", c.label},
                  {"a", c.test.name_a},
                  {"b", c.test.name_b},
                  {"pairs_over", c.first_fold_only ? "sequences of one seed" : "(seed, sequence)"}};
    for (const stages::MetricComparison& k : c.test.metrics) {
      entry[k.key] = {{"pairs", k.pairs},
                      {"mean_a", value_json(k.mean_a)},
                      {"mean_b", value_json(k.mean_b)},
                      {"t_p", k.t_test ? value_json(k.t_test->p_value) : nullptr},
                      {"wilcoxon_p", k.wilcoxon ? value_json(k.wilcoxon->p_value) : nullptr}};
    }
    list.push_back(entry);
  }
  return list;
}

}  // namespace

std::string synthetic_markdown(const SyntheticTables& t) {
  std::ostringstream out;
  data_block(out, t);
  table_three(out, t);
  st_cfm_table(out, t);
  comparison_table(out, t);
  expectations_block(out, t);
  timings_block(out, t);
  return out.str();
}

std::string synthetic_json(const SyntheticTables& t) {
  const ProtocolConfig& c = *t.input.config;
  const std::vector<std::string>& folds = t.input.folds;
  json rows = json::object(), st_cfm = json::object(), columns = json::array();
  for (std::size_t key : kAllKeys) columns.push_back(stages::metric_keys()[key]);
  for (std::size_t m = 0; m < t.cells.size(); ++m) {
    const SyntheticCell& cell = t.cells[m];
    json entry = {{"method", cell.method},
                  {"one_run_for_every_seed", t.input.same_in_every_fold[m]}};
    for (std::size_t key = 0; key < cell.metrics.size(); ++key) {
      entry[stages::metric_keys()[key]] = spread_json(cell.metrics[key], folds);
    }
    entry["per_sequence"] = sequences_json(t.input.results[m], folds);
    rows[cell.row][cell.mode] = entry;
    for (std::size_t key = 0; cell.has_confidence && key < cell.confidence.size(); ++key) {
      st_cfm[cell.row][stages::confidence_keys()[key]] = spread_json(cell.confidence[key], folds);
    }
  }
  json expectations = json::array(), timings = json::array();
  for (const Expectation& e : t.expectations) {
    expectations.push_back({{"statement", e.statement},
                            {"holds", e.holds ? json(*e.holds) : json(nullptr)},
                            {"evidence", e.evidence}});
  }
  double total = 0.0;
  for (const StepTiming& s : t.input.timings) {
    timings.push_back({{"step", s.step}, {"wall_s", s.wall_s}, {"this_run", s.this_run}});
    total += s.wall_s;
  }
  json sequences = json::array();
  if (!t.input.results.empty() && !t.input.results[0].empty()) {
    for (const stages::SequenceMetrics& s : t.input.results[0][0].sequences)
      sequences.push_back(s.name);
  }
  const json out = {{"protocol", "synthetic"},
                    {"data",
                     {{"width", c.synthetic.width},
                      {"height", c.synthetic.height},
                      {"source", split_json(c.synthetic.source, true)},
                      {"train", split_json(c.synthetic.train, false)},
                      {"test", split_json(c.synthetic.test, true)}}},
                    {"seeds", c.training.seeds},
                    {"folds", folds},
                    {"test_sequences", sequences},
                    {"stages", stages_json(c)},
                    {"columns", columns},
                    {"rows", rows},
                    {"st_cfm", st_cfm},
                    {"comparisons", comparisons_json(t)},
                    {"expectations", expectations},
                    {"timings", timings},
                    {"total_wall_s", total}};
  return out.dump(1) + "\n";
}

}  // namespace tistsl::tools
