#include "stages/eval/results_text.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

using nlohmann::json;

json number(double value) { return std::isnan(value) ? json(nullptr) : json(value); }

// The six metrics, then the optional keys `result` evaluated: depth MAE, confidence.
json values_json(const EvaluationResult& result, const MetricValues& values, double depth_mae,
                 const ConfidenceValues& confidence) {
  json object = json::object();
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    object[metric_keys()[key]] = number(metric_value(values, key));
  }
  if (result.has_depth) object["depth_MAE_mm"] = number(depth_mae);
  if (result.has_confidence) {
    for (std::size_t key = 0; key < confidence_keys().size(); ++key) {
      object[confidence_keys()[key]] = number(confidence_value(confidence, key));
    }
  }
  return object;
}

json per_frame_json(const SequenceMetrics& sequence, bool has_depth) {
  json epe = json::array(), bad3 = json::array();
  for (const FrameErrors& frame : sequence.frames) {
    epe.push_back(frame.pixels ? number(frame.epe_px) : json(nullptr));
    bad3.push_back(frame.pixels ? number(frame.bad3_pct) : json(nullptr));
  }
  json tepe = json::array(), tepe_bad3 = json::array(), tepe_r = json::array(),
       tepe_r_bad100 = json::array();
  for (const PairErrors& pair : sequence.pairs) {
    tepe.push_back(pair.pixels ? number(pair.tepe_px) : json(nullptr));
    tepe_bad3.push_back(pair.pixels ? number(pair.tepe_bad3_pct) : json(nullptr));
    tepe_r.push_back(pair.pixels ? number(pair.tepe_r) : json(nullptr));
    tepe_r_bad100.push_back(pair.pixels ? number(pair.tepe_r_bad100_pct) : json(nullptr));
  }
  json object = {{"EPE_px", epe},    {"bad3_pct", bad3},
                 {"TEPE_px", tepe},  {"TEPE_bad3_pct", tepe_bad3},
                 {"TEPE_r", tepe_r}, {"TEPE_r_bad100_pct", tepe_r_bad100}};
  if (has_depth) {
    json depth = json::array();
    for (const DepthErrors& frame : sequence.depth_frames) depth.push_back(number(frame.mae));
    object["depth_MAE_mm"] = depth;
  }
  return object;
}

json comparison_json(const MethodComparison& comparison) {
  json object = {
      {"a", comparison.name_a}, {"b", comparison.name_b}, {"unit", unit_name(comparison.unit)}};
  for (const MetricComparison& metric : comparison.metrics) {
    json entry = {{"pairs", metric.pairs},
                  {"mean_a", number(metric.mean_a)},
                  {"mean_b", number(metric.mean_b)}};
    entry["t_test"] = metric.t_test ? json{{"statistic", number(metric.t_test->statistic)},
                                           {"p_value", number(metric.t_test->p_value)}}
                                    : json(nullptr);
    entry["wilcoxon"] = metric.wilcoxon ? json{{"method", metric.wilcoxon->method},
                                               {"statistic", number(metric.wilcoxon->statistic)},
                                               {"p_value", number(metric.wilcoxon->p_value)}}
                                        : json(nullptr);
    object[metric.key] = entry;
  }
  return object;
}

std::string csv_number(double value) {
  if (std::isnan(value)) return "";
  char text[40];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string table_number(double value, int width) {
  char text[40];
  if (std::isnan(value)) {
    std::snprintf(text, sizeof(text), "%*s", width, "-");
  } else {
    std::snprintf(text, sizeof(text), "%*.4f", width, value);
  }
  return text;
}

std::string p_value_text(const std::optional<SignificanceTest>& test) {
  char text[40];
  std::snprintf(text, sizeof(text), "%10.3g", test ? test->p_value : kUndefined);
  return test ? text : std::string("         -");
}

std::string padded(const std::string& text, std::size_t width) {
  return text.size() >= width ? text + " " : text + std::string(width - text.size(), ' ');
}

}  // namespace

std::string metrics_json(const EvaluationResult& result, const MethodComparison* comparison) {
  json root;
  root["protocol"] = protocol_name(result.protocol);
  root["summary"] = values_json(result, result.summary, result.depth_mae_mm, result.confidence);
  json sequences = json::object(), per_frame = json::object();
  for (const SequenceMetrics& sequence : result.sequences) {
    sequences[sequence.name] =
        values_json(result, sequence.values, sequence.depth_mae_mm, sequence.confidence);
    per_frame[sequence.name] = per_frame_json(sequence, result.has_depth);
    per_frame[sequence.name]["frames"] = sequence.frame_count;
  }
  root["sequences"] = sequences;
  root["per_frame"] = per_frame;
  if (comparison != nullptr) root["comparison"] = comparison_json(*comparison);
  return root.dump(1) + "\n";
}

std::string metrics_csv(const EvaluationResult& result) {
  std::ostringstream out;
  out << "sequence,frames";
  for (const char* key : metric_keys()) out << "," << key;
  if (result.has_depth) out << ",depth_MAE_mm";
  if (result.has_confidence) {
    for (const char* key : confidence_keys()) out << "," << key;
  }
  out << "\n";
  const auto row = [&](const std::string& name, std::size_t frames, const MetricValues& values,
                       double depth, const ConfidenceValues& confidence) {
    out << name << "," << frames;
    for (std::size_t key = 0; key < metric_keys().size(); ++key) {
      out << "," << csv_number(metric_value(values, key));
    }
    if (result.has_depth) out << "," << csv_number(depth);
    for (std::size_t key = 0; result.has_confidence && key < confidence_keys().size(); ++key) {
      out << "," << csv_number(confidence_value(confidence, key));
    }
    out << "\n";
  };
  std::size_t total = 0;
  for (const SequenceMetrics& s : result.sequences) {
    row(s.name, s.frame_count, s.values, s.depth_mae_mm, s.confidence);
    total += s.frame_count;
  }
  row("summary", total, result.summary, result.depth_mae_mm, result.confidence);
  return out.str();
}

std::string metrics_table(const EvaluationResult& result, const MethodComparison* comparison) {
  std::size_t name_width = 9;
  for (const SequenceMetrics& s : result.sequences)
    name_width = std::max(name_width, s.name.size());
  std::ostringstream out;
  char heading[40];
  out << padded("sequence", name_width + 1) << "frames";
  for (const char* key : metric_keys()) {
    std::snprintf(heading, sizeof(heading), " %17s", key);
    out << heading;
  }
  if (result.has_depth) out << " depth_MAE_mm";
  if (result.has_confidence) {
    for (const char* key : confidence_keys()) {
      std::snprintf(heading, sizeof(heading), " %18s", key);
      out << heading;
    }
  }
  out << "\n";
  const auto row = [&](const std::string& name, const std::string& frames,
                       const MetricValues& values, double depth,
                       const ConfidenceValues& confidence) {
    out << padded(name, name_width + 1) << padded(frames, 6);
    for (std::size_t key = 0; key < metric_keys().size(); ++key) {
      out << " " << table_number(metric_value(values, key), 17);
    }
    if (result.has_depth) out << " " << table_number(depth, 12);
    for (std::size_t key = 0; result.has_confidence && key < confidence_keys().size(); ++key) {
      out << " " << table_number(confidence_value(confidence, key), 18);
    }
    out << "\n";
  };
  for (const SequenceMetrics& s : result.sequences) {
    row(s.name, std::to_string(s.frame_count), s.values, s.depth_mae_mm, s.confidence);
  }
  row("summary", "", result.summary, result.depth_mae_mm, result.confidence);
  if (comparison != nullptr) {
    out << "paired tests, " << comparison->name_a << " vs " << comparison->name_b << " over "
        << unit_name(comparison->unit) << " (p-values):\n";
    for (const MetricComparison& m : comparison->metrics) {
      out << "  " << padded(m.key, 18) << "n=" << padded(std::to_string(m.pairs), 6) << " t-test "
          << p_value_text(m.t_test) << "  wilcoxon " << p_value_text(m.wilcoxon) << "\n";
    }
  }
  return out.str();
}

void write_text_file(const std::string& path, const std::string& format, const std::string& text) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ignored;
  if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
  write_binary_file_atomic(path, format, text.data(), text.size());
}

}  // namespace tistsl::stages
