// Evaluation results as text: JSON, CSV and a small fixed-width table for the terminal.
//
// JSON: {"protocol", "summary": {six keys [, "depth_MAE_mm"] [, four confidence keys]},
// "sequences": {"<name>": {the same keys}}, "per_frame": {"<name>": {"frames": n, "EPE_px": [...],
// "bad3_pct": [...], "TEPE_px": [...] (one per pair (t-1, t), t >= 1), ..., "depth_MAE_mm":
// [...]}} and, with a comparison, "comparison": {"a", "b", "unit", "<key>": {pairs, mean_a,
// mean_b, t_test: {statistic, p_value}, wilcoxon: {method, statistic, p_value}}}. Undefined values
// are null. The confidence keys (confidence_keys(): confidence_auroc, confidence_mean,
// confidence_low_pct, error_gt1px_pct) appear only when the result evaluated confidence.
// CSV: header `sequence,frames,<six keys>[,depth_MAE_mm][,<confidence keys>]`, one row per
// sequence, then `summary`; undefined values are empty fields. Numbers keep 17 significant digits.
// Stateless, thread-safe.
#pragma once

#include <string>

#include "stages/eval/comparison.h"
#include "stages/eval/sequence_evaluator.h"

namespace tistsl::stages {

std::string metrics_json(const EvaluationResult& result,
                         const MethodComparison* comparison = nullptr);

std::string metrics_csv(const EvaluationResult& result);

// One line per sequence and a summary line, values with 4 decimals ("-" when undefined); with a
// comparison, one more block with the p-values per key.
std::string metrics_table(const EvaluationResult& result,
                          const MethodComparison* comparison = nullptr);

// Writes `text` to `path` atomically (temporary file, then rename); `format` names it in errors
// ("JSON 'x.json': ..."). Creates missing parent folders.
void write_text_file(const std::string& path, const std::string& format, const std::string& text);

}  // namespace tistsl::stages
