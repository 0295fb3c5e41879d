#include "stages/eval/comparison.h"

#include <cmath>
#include <stdexcept>

namespace tistsl::stages {

namespace {

// The per-frame (key < 2) or per-pair value of `key` at position i of a sequence.
double frame_value(const SequenceMetrics& sequence, std::size_t key, std::size_t i) {
  if (key == 0) return sequence.frames[i].pixels ? sequence.frames[i].epe_px : kUndefined;
  if (key == 1) return sequence.frames[i].pixels ? sequence.frames[i].bad3_pct : kUndefined;
  const PairErrors& pair = sequence.pairs[i];
  if (pair.pixels == 0) return kUndefined;
  const double values[] = {pair.tepe_px, pair.tepe_bad3_pct, pair.tepe_r, pair.tepe_r_bad100_pct};
  return values[key - 2];
}

void append_if_both(double a, double b, std::vector<double>* values_a,
                    std::vector<double>* values_b) {
  if (std::isnan(a) || std::isnan(b)) return;
  values_a->push_back(a);
  values_b->push_back(b);
}

double mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return values.empty() ? kUndefined : sum / static_cast<double>(values.size());
}

void require_same_sequences(const EvaluationResult& a, const EvaluationResult& b) {
  if (a.sequences.size() != b.sequences.size()) {
    throw std::invalid_argument("comparison: the methods have " +
                                std::to_string(a.sequences.size()) + " and " +
                                std::to_string(b.sequences.size()) + " sequences");
  }
  for (std::size_t s = 0; s < a.sequences.size(); ++s) {
    const SequenceMetrics& x = a.sequences[s];
    const SequenceMetrics& y = b.sequences[s];
    if (x.name != y.name || x.frame_count != y.frame_count) {
      throw std::invalid_argument("comparison: sequence " + std::to_string(s) + " is '" + x.name +
                                  "' (" + std::to_string(x.frame_count) + " frames) and '" +
                                  y.name + "' (" + std::to_string(y.frame_count) + " frames)");
    }
  }
}

}  // namespace

std::string unit_name(ComparisonUnit unit) {
  return unit == ComparisonUnit::kFrames ? "frames" : "sequences";
}

void paired_values(const EvaluationResult& a, const EvaluationResult& b, std::size_t key,
                   ComparisonUnit unit, std::vector<double>* values_a,
                   std::vector<double>* values_b) {
  require_same_sequences(a, b);
  for (std::size_t s = 0; s < a.sequences.size(); ++s) {
    const SequenceMetrics& x = a.sequences[s];
    const SequenceMetrics& y = b.sequences[s];
    if (unit == ComparisonUnit::kSequences) {
      append_if_both(metric_value(x.values, key), metric_value(y.values, key), values_a, values_b);
      continue;
    }
    const std::size_t count = key < 2 ? x.frames.size() : x.pairs.size();
    for (std::size_t i = 0; i < count; ++i) {
      append_if_both(frame_value(x, key, i), frame_value(y, key, i), values_a, values_b);
    }
  }
}

MethodComparison compare_methods(const EvaluationResult& a, const EvaluationResult& b,
                                 const std::string& name_a, const std::string& name_b,
                                 ComparisonUnit unit) {
  MethodComparison comparison{name_a, name_b, unit, {}};
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    std::vector<double> values_a, values_b;
    paired_values(a, b, key, unit, &values_a, &values_b);
    MetricComparison metric;
    metric.key = metric_keys()[key];
    metric.pairs = values_a.size();
    metric.mean_a = mean(values_a);
    metric.mean_b = mean(values_b);
    if (values_a.size() >= 2) metric.t_test = paired_t_test(values_a, values_b);
    if (values_a != values_b) metric.wilcoxon = wilcoxon_signed_rank(values_a, values_b);
    comparison.metrics.push_back(metric);
  }
  return comparison;
}

}  // namespace tistsl::stages
