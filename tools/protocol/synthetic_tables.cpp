#include "tools/protocol/synthetic_tables.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tools/protocol/paper_tables.h"

namespace tistsl::tools {

namespace {

using stages::EvaluationResult;
constexpr stages::InferenceMode kBidirectional = stages::InferenceMode::kBidirectional;
constexpr stages::InferenceMode kForward = stages::InferenceMode::kForward;
constexpr stages::InferenceMode kImage = stages::InferenceMode::kImage;

constexpr std::size_t kEpe = 0, kTepe = 2;  // stages::metric_keys() indices
constexpr std::size_t kAuroc = 0;           // stages::confidence_keys() index
constexpr double kAurocTarget = 0.7;
constexpr double kSignificance = 0.05;

SeedSpread spread(std::vector<double> per_seed) {
  SeedSpread s;
  s.per_seed = std::move(per_seed);
  std::vector<double> defined;
  for (double v : s.per_seed) {
    if (std::isfinite(v)) defined.push_back(v);
  }
  if (defined.empty()) return s;
  double sum = 0.0;
  s.min = s.max = defined.front();
  for (double v : defined) {
    sum += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.mean = sum / static_cast<double>(defined.size());
  if (defined.size() < 2) return s;
  double squares = 0.0;
  for (double v : defined) squares += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(squares / static_cast<double>(defined.size() - 1));
  return s;
}

SyntheticCell make_cell(const ProtocolMethod& m, const std::vector<EvaluationResult>& folds) {
  const std::string mode = m.matcher.network() ? stages::inference_mode_name(m.mode) : "-";
  SyntheticCell cell{m.name, m.row, mode, {}, !folds.empty(), {}};
  for (std::size_t key = 0; key < cell.metrics.size(); ++key) {
    std::vector<double> values;
    for (const EvaluationResult& f : folds) values.push_back(stages::metric_value(f.summary, key));
    cell.metrics[key] = spread(values);
  }
  for (const EvaluationResult& f : folds)
    cell.has_confidence = cell.has_confidence && f.has_confidence;
  for (std::size_t key = 0; cell.has_confidence && key < cell.confidence.size(); ++key) {
    std::vector<double> values;
    for (const EvaluationResult& f : folds) {
      values.push_back(stages::confidence_value(f.confidence, key));
    }
    cell.confidence[key] = spread(values);
  }
  return cell;
}

// A over B, paired over (seed, sequence); a method whose run serves every fold is paired with
// each seed's run of the other, and two such methods over one fold (the others repeat it).
SyntheticComparison compare(const SyntheticTableInput& in, const std::string& label, std::size_t a,
                            std::size_t b) {
  SyntheticComparison c{label, a, b, in.same_in_every_fold[a] && in.same_in_every_fold[b], {}};
  const std::size_t folds = c.first_fold_only ? 1 : in.folds.size();
  const std::vector<std::string> names(in.folds.begin(), in.folds.begin() + folds);
  const auto pooled = [&](std::size_t m) {
    return pooled_result({in.results[m].begin(), in.results[m].begin() + folds}, names);
  };
  const std::vector<ProtocolMethod>& methods = in.config->methods;
  c.test = stages::compare_methods(pooled(a), pooled(b), methods[a].name, methods[b].name,
                                   stages::ComparisonUnit::kSequences);
  return c;
}

// Mean over seeds of method m's key; NaN for a missing method.
double mean_of(const SyntheticTables& t, std::size_t m, std::size_t key) {
  return m < t.cells.size() ? t.cells[m].metrics[key].mean : stages::kUndefined;
}

std::optional<bool> both(std::optional<bool> a, std::optional<bool> b) {
  if (!a || !b) return std::nullopt;
  return *a && *b;
}

std::optional<bool> less(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b)) return std::nullopt;
  return a < b;
}

// Three decimals: the expectations are decided on differences the tables' two may hide.
std::string versus(const char* key, double a, double b) {
  return std::string(key) + " " + format_value(a, "%.3f") + " vs " + format_value(b, "%.3f");
}

void expect_r2_beats_r1(SyntheticTables& t) {
  const ProtocolConfig& c = *t.input.config;
  const std::size_t r2 = find_method(c, "R2", kForward), r1 = find_method(c, "R1", kForward);
  if (r2 == c.methods.size() || r1 == c.methods.size()) return;
  const double e2 = mean_of(t, r2, kEpe), e1 = mean_of(t, r1, kEpe);
  const double t2 = mean_of(t, r2, kTepe), t1 = mean_of(t, r1, kTepe);
  t.expectations.push_back({"R2 beats R1 in EPE and TEPE (FVP output)",
                            both(less(e2, e1), less(t2, t1)),
                            versus("EPE", e2, e1) + ", " + versus("TEPE", t2, t1)});
}

void expect_fvp_beats_ip(SyntheticTables& t, const std::string& row) {
  const ProtocolConfig& c = *t.input.config;
  const std::size_t fvp = find_method(c, row, kForward), ip = find_method(c, row, kImage);
  if (fvp == c.methods.size() || ip == c.methods.size()) return;
  const double a = mean_of(t, fvp, kTepe), b = mean_of(t, ip, kTepe);
  t.expectations.push_back(
      {row + ": FVP beats IP in TEPE", less(a, b), versus("TEPE (FVP vs IP)", a, b)});
}

void expect_auroc(SyntheticTables& t, const std::string& row) {
  const std::size_t m = find_method(*t.input.config, row, kBidirectional);
  if (m == t.cells.size() || !t.cells[m].has_confidence) return;
  const double auroc = t.cells[m].confidence[kAuroc].mean;
  t.expectations.push_back({row + ": AUROC of 1 - W above 0.7 (error > 1 px)",
                            less(kAurocTarget, auroc), "AUROC " + format_value(auroc, "%.3f")});
}

// "No worse": not higher on average, or higher without a significant paired difference.
void expect_v2v_no_worse(SyntheticTables& t, const std::string& row) {
  const ProtocolConfig& c = *t.input.config;
  const std::size_t v = find_method(c, row, kForward);
  const ProtocolStage* stage = v < c.methods.size() ? find_stage(c, c.methods[v].weights) : nullptr;
  if (stage == nullptr || stage->train.stage != "v2v" || stage->from == "init") return;
  std::size_t i = c.methods.size();
  for (std::size_t m = 0; m < c.methods.size(); ++m) {
    if (c.methods[m].weights == stage->from && c.methods[m].mode == kForward) i = m;
  }
  if (i == c.methods.size()) return;
  const SyntheticComparison paired = compare(t.input, "", v, i);
  std::optional<bool> holds = true;
  std::string evidence;
  for (std::size_t key : {kEpe, kTepe}) {
    const stages::MetricComparison& k = paired.test.metrics[key];
    const double p = k.t_test ? k.t_test->p_value : stages::kUndefined;
    const std::optional<bool> lower = less(k.mean_a, k.mean_b);
    const std::optional<bool> fine =
        lower ? std::optional<bool>(*lower || k.mean_a == k.mean_b || !(p < kSignificance))
              : std::nullopt;
    holds = both(holds, fine);
    evidence += (evidence.empty() ? "" : ", ") +
                versus(stages::metric_keys()[key], k.mean_a, k.mean_b) + " (t-test p " +
                format_value(p, "%.3g") + ")";
  }
  t.expectations.push_back(
      {row + " (V2V) no worse than " + c.methods[i].row + " (I2V) in EPE and TEPE (FVP output)",
       holds, evidence});
}

// The settings that make two rows' training comparable.
std::string schedule(const stages::TrainConfig& t) {
  char text[160];
  std::snprintf(
      text, sizeof text, "steps %lld, lr %g, batch %lld, clip %lld, crop %dx%d, iters %lld",
      static_cast<long long>(t.steps), t.lr, static_cast<long long>(t.batch),
      static_cast<long long>(t.clip), t.crop_height, t.crop_width, static_cast<long long>(t.iters));
  return text;
}

void expect_same_schedule(SyntheticTables& t) {
  const ProtocolConfig& c = *t.input.config;
  std::string first, name, differs;
  for (const ProtocolMethod& m : c.methods) {
    const ProtocolStage* stage = m.matcher.network() ? find_stage(c, m.weights) : nullptr;
    if (stage == nullptr || stage->train.stage == "pretrain") continue;
    if (first.empty()) {
      first = schedule(stage->train);
      name = stage->name;
    } else if (schedule(stage->train) != first && differs.empty()) {
      differs =
          stage->name + " trains with " + schedule(stage->train) + ", " + name + " with " + first;
    }
  }
  if (first.empty()) return;
  t.expectations.push_back({"Every I2V / V2V row trains with the same schedule", differs.empty(),
                            differs.empty() ? first : differs});
}

}  // namespace

std::string format_value(double value, const char* format) {
  if (!std::isfinite(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

std::size_t find_method(const ProtocolConfig& config, const std::string& row,
                        stages::InferenceMode mode) {
  for (std::size_t m = 0; m < config.methods.size(); ++m) {
    if (config.methods[m].row == row && config.methods[m].mode == mode) return m;
  }
  return config.methods.size();
}

std::vector<std::string> table_rows(const ProtocolConfig& config) {
  std::vector<std::string> rows;
  for (const ProtocolMethod& m : config.methods) {
    if (std::find(rows.begin(), rows.end(), m.row) == rows.end()) rows.push_back(m.row);
  }
  return rows;
}

SyntheticTables make_synthetic_tables(SyntheticTableInput input) {
  const std::size_t methods = input.config->methods.size();
  if (input.results.size() != methods || input.same_in_every_fold.size() != methods) {
    throw std::invalid_argument("synthetic tables need one result list per method");
  }
  for (const std::vector<EvaluationResult>& folds : input.results) {
    if (folds.size() != input.folds.size()) {
      throw std::invalid_argument("synthetic tables need one result per method and seed");
    }
  }
  SyntheticTables t{std::move(input), {}, {}, {}};
  const ProtocolConfig& c = *t.input.config;
  for (std::size_t m = 0; m < methods; ++m) {
    t.cells.push_back(make_cell(c.methods[m], t.input.results[m]));
  }
  const auto add = [&](const std::string& label, std::size_t a, std::size_t b) {
    if (a < methods && b < methods) t.comparisons.push_back(compare(t.input, label, a, b));
  };
  add("R2 vs R1", find_method(c, "R2", kForward), find_method(c, "R1", kForward));
  for (const std::string& row : table_rows(c)) {
    add(row + ": FVP vs IP", find_method(c, row, kForward), find_method(c, row, kImage));
  }
  add("R5 vs R2", find_method(c, "R5", kForward), find_method(c, "R2", kForward));
  add("R5 vs R4", find_method(c, "R5", kForward), find_method(c, "R4", kForward));
  expect_r2_beats_r1(t);
  for (const std::string& row : table_rows(c)) expect_fvp_beats_ip(t, row);
  for (const std::string& row : table_rows(c)) expect_auroc(t, row);
  for (const std::string& row : table_rows(c)) expect_v2v_no_worse(t, row);
  expect_same_schedule(t);
  return t;
}

}  // namespace tistsl::tools
