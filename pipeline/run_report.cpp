#include "pipeline/run_report.h"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace tistsl::pipeline {

double StageTiming::median() const { return nearest_rank(seconds, 0.5); }
double StageTiming::p90() const { return nearest_rank(seconds, 0.9); }
double StageTiming::total() const {
  double sum = 0.0;
  for (const double s : seconds) sum += s;
  return sum;
}

double nearest_rank(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(fraction * values.size()));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      double kb = 0;
      status >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

}  // namespace tistsl::pipeline
