#include "stages/eval/report.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "stages/eval/results_text.h"

namespace tistsl::stages {

namespace {

std::string cell(double value, const char* format = "%.4f") {
  if (std::isnan(value)) return "<td>-</td>";
  char text[48];
  std::snprintf(text, sizeof(text), format, value);
  return std::string("<td>") + text + "</td>";
}

void metric_header(std::ostringstream& out, const std::string& first, bool depth) {
  out << "<tr><th>" << html_escape(first) << "</th>";
  for (const char* key : metric_keys()) out << "<th>" << key << "</th>";
  if (depth) out << "<th>depth_MAE_mm</th>";
  out << "</tr>\n";
}

void metric_row(std::ostringstream& out, const std::string& name, const MetricValues& values,
                bool depth, double depth_mae) {
  out << "<tr><td>" << html_escape(name) << "</td>";
  for (std::size_t key = 0; key < metric_keys().size(); ++key) {
    out << cell(metric_value(values, key));
  }
  if (depth) out << cell(depth_mae);
  out << "</tr>\n";
}

void summary_tables(std::ostringstream& out, const ReportPage& page) {
  bool depth = false;
  for (const ReportMethod& m : page.methods) depth = depth || (m.result && m.result->has_depth);
  out << "<h2>Summary</h2>\n<table>\n";
  metric_header(out, "method", depth);
  for (const ReportMethod& m : page.methods) {
    if (m.result) metric_row(out, m.name, m.result->summary, depth, m.result->depth_mae_mm);
  }
  out << "</table>\n";
  for (const ReportMethod& m : page.methods) {
    if (!m.result) continue;
    out << "<h3>" << html_escape(m.name) << " per sequence (protocol "
        << protocol_name(m.result->protocol) << ")</h3>\n<table>\n";
    metric_header(out, "sequence", m.result->has_depth);
    for (const SequenceMetrics& s : m.result->sequences) {
      metric_row(out, s.name + " (" + std::to_string(s.frame_count) + " frames)", s.values,
                 m.result->has_depth, s.depth_mae_mm);
    }
    out << "</table>\n";
  }
}

void comparison_table(std::ostringstream& out, const MethodComparison& comparison) {
  out << "<h2>Paired tests: " << html_escape(comparison.name_a) << " vs "
      << html_escape(comparison.name_b) << " over " << unit_name(comparison.unit)
      << "</h2>\n<table>\n<tr><th>metric</th><th>pairs</th><th>mean "
      << html_escape(comparison.name_a) << "</th><th>mean " << html_escape(comparison.name_b)
      << "</th><th>t</th><th>p (t-test)</th><th>W</th><th>p (Wilcoxon)</th></tr>\n";
  for (const MetricComparison& m : comparison.metrics) {
    out << "<tr><td>" << m.key << "</td><td>" << m.pairs << "</td>" << cell(m.mean_a)
        << cell(m.mean_b);
    out << (m.t_test ? cell(m.t_test->statistic) + cell(m.t_test->p_value, "%.3g")
                     : "<td>-</td><td>-</td>");
    out << (m.wilcoxon ? cell(m.wilcoxon->statistic, "%.1f") + cell(m.wilcoxon->p_value, "%.3g")
                       : "<td>-</td><td>-</td>");
    out << "</tr>\n";
  }
  out << "</table>\n";
}

// Small pictures are enlarged by a whole factor (nearest neighbour, pixels stay crisp) so that they
// are at least kMinDisplayWidth wide on the page.
constexpr int kMinDisplayWidth = 320;

cv::Mat for_display(const cv::Mat& image) {
  if (image.empty() || image.cols >= kMinDisplayWidth) return image;
  const int factor = (kMinDisplayWidth + image.cols - 1) / image.cols;
  cv::Mat enlarged;
  cv::resize(image, enlarged, cv::Size(), factor, factor, cv::INTER_NEAREST);
  return enlarged;
}

void picture_section(std::ostringstream& out, const ReportSection& section) {
  out << "<h2>" << html_escape(section.title) << "</h2>\n";
  if (!section.note.empty()) out << "<p>" << html_escape(section.note) << "</p>\n";
  out << "<div class=\"row\">\n";
  for (const ReportImage& image : section.images) {
    out << "<figure><img alt=\"" << html_escape(image.caption) << "\" src=\""
        << png_data_uri(for_display(image.image)) << "\"><figcaption>" << html_escape(image.caption)
        << "</figcaption></figure>\n";
  }
  out << "</div>\n";
}

}  // namespace

std::string base64_encode(const std::vector<unsigned char>& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string encoded;
  encoded.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t left = bytes.size() - i;
    const unsigned int chunk = (static_cast<unsigned int>(bytes[i]) << 16) |
                               (left > 1 ? static_cast<unsigned int>(bytes[i + 1]) << 8 : 0u) |
                               (left > 2 ? static_cast<unsigned int>(bytes[i + 2]) : 0u);
    encoded += kAlphabet[(chunk >> 18) & 63];
    encoded += kAlphabet[(chunk >> 12) & 63];
    encoded += left > 1 ? kAlphabet[(chunk >> 6) & 63] : '=';
    encoded += left > 2 ? kAlphabet[chunk & 63] : '=';
  }
  return encoded;
}

std::string png_data_uri(const cv::Mat& image) {
  std::vector<unsigned char> png;
  if (image.empty() || !cv::imencode(".png", image, png)) {
    throw std::runtime_error("report: cannot encode a " + std::to_string(image.cols) + "x" +
                             std::to_string(image.rows) + " picture as PNG");
  }
  return "data:image/png;base64," + base64_encode(png);
}

std::string html_escape(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    switch (c) {
      case '&':
        escaped += "&amp;";
        break;
      case '<':
        escaped += "&lt;";
        break;
      case '>':
        escaped += "&gt;";
        break;
      case '"':
        escaped += "&quot;";
        break;
      case '\'':
        escaped += "&#39;";
        break;
      default:
        escaped += c;
    }
  }
  return escaped;
}

std::string render_report_html(const ReportPage& page) {
  std::ostringstream out;
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
      << html_escape(page.title) << "</title>\n<style>\n"
      << "body{font-family:sans-serif;margin:1.5em;color:#222}\n"
      << "table{border-collapse:collapse;margin:0.5em 0}\n"
      << "td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}\n"
      << "td:first-child,th:first-child{text-align:left}\n"
      << ".row{display:flex;flex-wrap:wrap;gap:12px}\n"
      << "figure{margin:0}img{image-rendering:pixelated;max-width:100%}\n"
      << "figcaption{font-size:0.85em;color:#555}\n</style>\n</head>\n<body>\n"
      << "<h1>" << html_escape(page.title) << "</h1>\n";
  if (!page.command.empty()) out << "<p><code>" << html_escape(page.command) << "</code></p>\n";
  summary_tables(out, page);
  if (page.comparison != nullptr) comparison_table(out, *page.comparison);
  for (const ReportSection& section : page.sections) picture_section(out, section);
  out << "</body>\n</html>\n";
  return out.str();
}

void write_report_html(const std::string& path, const ReportPage& page) {
  write_text_file(path, "HTML", render_report_html(page));
}

}  // namespace tistsl::stages
