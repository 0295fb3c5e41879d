// A self-contained HTML evaluation report (`report.html`): the metric tables, the paired tests and
// pictures embedded as base64 PNG data URIs, so the one file opens anywhere without its folder.
// Pictures narrower than 320 px are enlarged by a whole factor (nearest neighbour) for display.
// Stateless and thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stages/eval/comparison.h"
#include "stages/eval/sequence_evaluator.h"

namespace tistsl::stages {

struct ReportImage {
  std::string caption;
  cv::Mat image;  // CV_8UC3 BGR or CV_8UC1
};

struct ReportSection {
  std::string title;
  std::string note;  // one paragraph of plain text, may be empty
  std::vector<ReportImage> images;
};

struct ReportMethod {
  std::string name;
  const EvaluationResult* result = nullptr;  // not owned
};

struct ReportPage {
  std::string title = "tistsl evaluation";
  std::string command;                // the command line that produced it, shown verbatim
  std::vector<ReportMethod> methods;  // one summary table row each; per-sequence tables too
  const MethodComparison* comparison = nullptr;  // optional, not owned
  std::vector<ReportSection> sections;           // pictures, in order
};

// RFC 4648 base64 with padding.
std::string base64_encode(const std::vector<unsigned char>& bytes);

// "data:image/png;base64,..." of the PNG encoding of `image`. Throws std::runtime_error when it
// cannot be encoded.
std::string png_data_uri(const cv::Mat& image);

// Text with &, <, >, " and ' escaped for HTML.
std::string html_escape(const std::string& text);

// The page as one HTML document.
std::string render_report_html(const ReportPage& page);

// render_report_html written atomically ("HTML 'path': ..." errors); parent folders created.
void write_report_html(const std::string& path, const ReportPage& page);

}  // namespace tistsl::stages
