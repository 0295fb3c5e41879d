// The paper's Table I / II layout for the methods a protocol ran: one row per method, the six CODD
// columns in the paper's order (TEPE, delta_t 3px, TEPE_r, delta_t 100%, EPE, delta 3px) plus
// the depth MAE (mm) where calibration gives it; one table per fold and one of the mean over folds
// (SCARED cross-validation; Hamlyn has the one fold "all"); and the paired significance of the
// first method against each other one (paired t-test and Wilcoxon signed-rank over sequences
// and over frames, the folds' sequences pooled). Stateless and thread-safe.
#pragma once

#include <string>
#include <vector>

#include "stages/eval/comparison.h"
#include "stages/eval/sequence_evaluator.h"

namespace tistsl::tools {

struct ProtocolTables {
  std::string protocol;                                        // "scared" | "hamlyn"
  std::vector<std::string> folds;                              // "subject_1", ... or "all"
  std::vector<std::string> methods;                            // row labels, first = reference
  std::vector<std::vector<stages::EvaluationResult>> results;  // [method][fold]
  std::vector<stages::EvaluationResult> pooled;                // [method]: every fold's sequences
  std::vector<stages::MethodComparison> by_sequences;          // [m - 1]: method 0 against m
  std::vector<stages::MethodComparison> by_frames;             // likewise, paired over frames
};

// Every fold's sequences in one result, named "FOLD/SEQUENCE", with the protocol's summary.
stages::EvaluationResult pooled_result(const std::vector<stages::EvaluationResult>& folds,
                                       const std::vector<std::string>& fold_names);

// The mean over folds of each summary value (and of the depth MAE), NaN folds left out.
struct FoldMean {
  stages::MetricValues values;
  double depth_mae_mm = stages::kUndefined;
};
FoldMean mean_over_folds(const std::vector<stages::EvaluationResult>& folds);

// Pools the folds and compares method 0 with every other method. Throws std::invalid_argument
// when the sizes disagree or two methods were not evaluated on the same sequences.
ProtocolTables make_tables(const std::string& protocol, const std::vector<std::string>& folds,
                           const std::vector<std::string>& methods,
                           std::vector<std::vector<stages::EvaluationResult>> results);

// table.md: the tables as GitHub Markdown, 2 decimals as in the paper, p-values 3 digits.
std::string tables_markdown(const ProtocolTables& tables);

// table.json: {"protocol", "columns", "methods", "folds": {FOLD: {METHOD: {key: value}}},
// "mean_over_folds": {METHOD: {...}}, "significance": {"reference", "against": {METHOD:
// {"sequences"|"frames": {key: {pairs, mean_a, mean_b, t_p, wilcoxon_p}}}}}}; null = undefined.
std::string tables_json(const ProtocolTables& tables);

}  // namespace tistsl::tools
