#include "tools/protocol/paper_tables.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace tistsl::tools {

namespace {

using stages::EvaluationResult;
using stages::MethodComparison;
using stages::MetricValues;

// The paper's column order as metric_keys() indices, and the headers.
constexpr std::array<std::size_t, 6> kColumns = {2, 3, 4, 5, 0, 1};
const std::array<const char*, 6> kHeaders = {"TEPE (px)",   "δt 3px (%)", "TEPE_r",
                                             "δt 100% (%)", "EPE (px)",   "δ 3px (%)"};

std::string number(double value, const char* format = "%.2f") {
  if (!std::isfinite(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

std::string p_value(const std::optional<stages::SignificanceTest>& test) {
  return test ? number(test->p_value, "%.3g") : "-";
}

nlohmann::json value_json(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json values_json(const MetricValues& values, double depth_mae_mm, bool has_depth) {
  nlohmann::json row = nlohmann::json::object();
  for (std::size_t key : kColumns) {
    row[stages::metric_keys()[key]] = value_json(stages::metric_value(values, key));
  }
  if (has_depth) row["depth_MAE_mm"] = value_json(depth_mae_mm);
  return row;
}

bool any_depth(const ProtocolTables& t) {
  for (const EvaluationResult& r : t.pooled) {
    if (r.has_depth) return true;
  }
  return false;
}

// One Markdown table: a row per method.
void metric_table(std::ostringstream& out, const ProtocolTables& t,
                  const std::vector<MetricValues>& rows, const std::vector<double>& depth) {
  const bool with_depth = any_depth(t);
  out << "| Method |";
  for (const char* header : kHeaders) out << " " << header << " |";
  out << (with_depth ? " depth MAE (mm) |\n" : "\n") << "| --- |";
  for (std::size_t i = 0; i < kHeaders.size(); ++i) out << " ---: |";
  out << (with_depth ? " ---: |\n" : "\n");
  for (std::size_t m = 0; m < t.methods.size(); ++m) {
    out << "| " << t.methods[m] << " |";
    for (std::size_t key : kColumns)
      out << " " << number(stages::metric_value(rows[m], key)) << " |";
    out << (with_depth ? " " + number(depth[m]) + " |\n" : "\n");
  }
  out << "\n";
}

void significance_table(std::ostringstream& out, const ProtocolTables& t) {
  if (t.methods.size() < 2) return;
  out << "## Paired significance: " << t.methods[0] << " against each method\n\n"
      << "Two-sided p-values, paired t-test / Wilcoxon signed-rank, over the test sequences and "
         "over frames (TEPE keys: frame pairs), every fold pooled.\n\n| Method | paired over |";
  for (const char* header : kHeaders) out << " " << header << " |";
  out << "\n| --- | --- |";
  for (std::size_t i = 0; i < kHeaders.size(); ++i) out << " ---: |";
  out << "\n";
  for (std::size_t m = 1; m < t.methods.size(); ++m) {
    for (const MethodComparison* c : {&t.by_sequences[m - 1], &t.by_frames[m - 1]}) {
      out << "| " << t.methods[m] << " | " << stages::unit_name(c->unit) << " |";
      for (std::size_t key : kColumns) {
        const stages::MetricComparison& k = c->metrics[key];
        out << " " << p_value(k.t_test) << " / " << p_value(k.wilcoxon) << " |";
      }
      out << "\n";
    }
  }
  out << "\n";
}

nlohmann::json comparison_json(const MethodComparison& c) {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t key : kColumns) {
    const stages::MetricComparison& k = c.metrics[key];
    out[k.key] = {{"pairs", k.pairs},
                  {"mean_a", value_json(k.mean_a)},
                  {"mean_b", value_json(k.mean_b)},
                  {"t_p", k.t_test ? value_json(k.t_test->p_value) : nullptr},
                  {"wilcoxon_p", k.wilcoxon ? value_json(k.wilcoxon->p_value) : nullptr}};
  }
  return out;
}

}  // namespace

EvaluationResult pooled_result(const std::vector<EvaluationResult>& folds,
                               const std::vector<std::string>& fold_names) {
  if (folds.empty() || folds.size() != fold_names.size()) {
    throw std::invalid_argument("pooled_result needs one name per fold and at least one fold");
  }
  std::vector<stages::SequenceMetrics> sequences;
  bool has_depth = false;
  for (std::size_t f = 0; f < folds.size(); ++f) {
    has_depth = has_depth || folds[f].has_depth;
    for (stages::SequenceMetrics s : folds[f].sequences) {
      s.name = fold_names[f] + "/" + s.name;
      sequences.push_back(std::move(s));
    }
  }
  return stages::summarize(std::move(sequences), folds.front().protocol, has_depth);
}

FoldMean mean_over_folds(const std::vector<EvaluationResult>& folds) {
  FoldMean mean;
  for (std::size_t key = 0; key < stages::metric_keys().size(); ++key) {
    std::vector<double> column;
    for (const EvaluationResult& f : folds) column.push_back(stages::metric_value(f.summary, key));
    stages::metric_value(mean.values, key) = stages::mean_of_defined(column);
  }
  std::vector<double> depth;
  for (const EvaluationResult& f : folds) depth.push_back(f.depth_mae_mm);
  mean.depth_mae_mm = stages::mean_of_defined(depth);
  return mean;
}

ProtocolTables make_tables(const std::string& protocol, const std::vector<std::string>& folds,
                           const std::vector<std::string>& methods,
                           std::vector<std::vector<EvaluationResult>> results) {
  if (methods.empty() || results.size() != methods.size()) {
    throw std::invalid_argument("protocol tables need one result list per method");
  }
  ProtocolTables t{protocol, folds, methods, std::move(results), {}, {}, {}};
  for (const std::vector<EvaluationResult>& method : t.results) {
    t.pooled.push_back(pooled_result(method, folds));
  }
  for (std::size_t m = 1; m < methods.size(); ++m) {
    t.by_sequences.push_back(stages::compare_methods(
        t.pooled[0], t.pooled[m], methods[0], methods[m], stages::ComparisonUnit::kSequences));
    t.by_frames.push_back(stages::compare_methods(t.pooled[0], t.pooled[m], methods[0], methods[m],
                                                  stages::ComparisonUnit::kFrames));
  }
  return t;
}

std::string tables_markdown(const ProtocolTables& t) {
  std::ostringstream out;
  const bool scared = t.protocol == "scared";
  out << "# " << (scared ? "SCARED" : "Hamlyn") << " protocol (paper Table I layout)\n\n"
      << (scared ? "Leave-one-subject-out cross-validation; "
                 : "Trained on the SCARED subjects, tested on Hamlyn; ")
      << "metrics of the CODD protocol, each fold the unweighted mean over its test sequences; "
         "lower is better.\n\n";
  std::vector<MetricValues> rows;
  std::vector<double> depth;
  for (const std::vector<EvaluationResult>& method : t.results) {
    const FoldMean mean = mean_over_folds(method);
    rows.push_back(mean.values);
    depth.push_back(mean.depth_mae_mm);
  }
  if (t.folds.size() > 1) out << "## Mean over " << t.folds.size() << " folds\n\n";
  metric_table(out, t, rows, depth);
  for (std::size_t f = 0; f < t.folds.size() && t.folds.size() > 1; ++f) {
    rows.clear();
    depth.clear();
    for (const std::vector<EvaluationResult>& method : t.results) {
      rows.push_back(method[f].summary);
      depth.push_back(method[f].depth_mae_mm);
    }
    out << "## Fold " << t.folds[f] << " (" << t.results[0][f].sequences.size()
        << " test sequences)\n\n";
    metric_table(out, t, rows, depth);
  }
  significance_table(out, t);
  return out.str();
}

std::string tables_json(const ProtocolTables& t) {
  const bool with_depth = any_depth(t);
  nlohmann::json columns = nlohmann::json::array();
  for (std::size_t key : kColumns) columns.push_back(stages::metric_keys()[key]);
  if (with_depth) columns.push_back("depth_MAE_mm");
  nlohmann::json folds = nlohmann::json::object(), mean = nlohmann::json::object();
  for (std::size_t f = 0; f < t.folds.size(); ++f) {
    for (std::size_t m = 0; m < t.methods.size(); ++m) {
      const EvaluationResult& r = t.results[m][f];
      folds[t.folds[f]][t.methods[m]] = values_json(r.summary, r.depth_mae_mm, with_depth);
    }
  }
  nlohmann::json against = nlohmann::json::object();
  for (std::size_t m = 0; m < t.methods.size(); ++m) {
    const FoldMean fm = mean_over_folds(t.results[m]);
    mean[t.methods[m]] = values_json(fm.values, fm.depth_mae_mm, with_depth);
    if (m == 0) continue;
    against[t.methods[m]] = {{"sequences", comparison_json(t.by_sequences[m - 1])},
                             {"frames", comparison_json(t.by_frames[m - 1])}};
  }
  const nlohmann::json out = {
      {"protocol", t.protocol},
      {"columns", columns},
      {"methods", t.methods},
      {"folds", folds},
      {"mean_over_folds", mean},
      {"significance", {{"reference", t.methods[0]}, {"against", against}}}};
  return out.dump(1) + "\n";
}

}  // namespace tistsl::tools
