// The results of `tistsl protocol synthetic` in the paper's Table III layout: per row (P, R1..R5,
// SGBM; synthetic_config.h) and mode, each metric's value per training seed (the fold summary:
// the unweighted mean over the held-out sequences) and its mean, std and min..max over the seeds;
// the ST-CFM statistics of the bidirectional runs (mean W, % W < 0.5, AUROC of 1 - W against
// error > 1 px, and that error's base rate); paired t-tests and Wilcoxon tests over (seed,
// sequence) pairs for R2 vs R1, FVP vs IP on each row, R5 vs R2 and R5 vs R4 (FVP output); and the
// expectations the paper's Table III sets, checked against the numbers. Stateless, thread-safe.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "stages/eval/comparison.h"
#include "stages/eval/sequence_evaluator.h"
#include "tools/protocol/protocol_config.h"
#include "tools/protocol/protocol_timings.h"

namespace tistsl::tools {

struct SyntheticTableInput {
  const ProtocolConfig* config = nullptr;                      // methods, stages, data, seeds
  std::vector<std::string> folds;                              // "seed_S", the training seeds
  std::vector<std::vector<stages::EvaluationResult>> results;  // [method][fold]
  std::vector<bool> same_in_every_fold;  // [method]: one run serves every fold (weights that do
                                         // not depend on the seed: P, SGBM)
  std::vector<StepTiming> timings;
};

// One value over the training seeds; the statistics skip undefined (NaN) seeds.
struct SeedSpread {
  std::vector<double> per_seed;  // [fold]
  double mean = stages::kUndefined;
  double std = stages::kUndefined;  // sample standard deviation (n - 1); undefined for one seed
  double min = stages::kUndefined;
  double max = stages::kUndefined;
};

// One method: a row in one mode.
struct SyntheticCell {
  std::string method, row, mode;
  std::array<SeedSpread, 6> metrics;     // stages::metric_keys() order
  bool has_confidence = false;           // bidirectional: ST-CFM statistics below
  std::array<SeedSpread, 4> confidence;  // stages::confidence_keys() order
};

struct SyntheticComparison {
  std::string label;              // "R2 vs R1", "R3: FVP vs IP"
  std::size_t a = 0, b = 0;       // method indices
  bool first_fold_only = false;   // both runs serve every fold: pairs of one fold only
  stages::MethodComparison test;  // over the (seed, sequence) pairs, A - B
};

struct Expectation {
  std::string statement;      // "R2 beats R1 in EPE and TEPE (FVP output)"
  std::optional<bool> holds;  // empty when a value it needs is undefined
  std::string evidence;       // the numbers it was decided on
};

struct SyntheticTables {
  SyntheticTableInput input;
  std::vector<SyntheticCell> cells;  // [method]
  std::vector<SyntheticComparison> comparisons;
  std::vector<Expectation> expectations;
};

// Throws std::invalid_argument when the sizes disagree or two compared methods were not evaluated
// on the same sequences.
SyntheticTables make_synthetic_tables(SyntheticTableInput input);

// The method index of `row` in `mode`, or methods.size() when there is none.
std::size_t find_method(const ProtocolConfig& config, const std::string& row,
                        stages::InferenceMode mode);

// The methods' rows, each once, in the config's order.
std::vector<std::string> table_rows(const ProtocolConfig& config);

// `value` in printf `format`, "-" when undefined.
std::string format_value(double value, const char* format = "%.2f");

// table.md: the Table III block (FVP output), every mode, the ST-CFM statistics, the paired
// tests, the expectations and the timings; 2 decimals, p-values 3 digits.
std::string synthetic_markdown(const SyntheticTables& tables);

// table.json: {"protocol", "data", "seeds", "folds", "test_sequences", "stages", "columns",
// "rows": {ROW: {MODE: {"method", "one_run_for_every_seed", KEY: {"per_seed": {FOLD: v}, "mean",
// "std", "min", "max"}, "per_sequence": {"FOLD/SEQUENCE": {KEY: v}}}}},
// "st_cfm": {ROW: {KEY: spread}}, "comparisons": [{"label", "a", "b", "pairs_over", KEY: {pairs,
// mean_a, mean_b, t_p, wilcoxon_p}}], "expectations": [{"statement", "holds", "evidence"}],
// "timings": [{"step", "wall_s", "this_run"}], "total_wall_s"}; null = undefined.
std::string synthetic_json(const SyntheticTables& tables);

}  // namespace tistsl::tools
