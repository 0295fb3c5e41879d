// What a run measured: the wall time of every stage call, frames per second, and the small
// statistics the benchmarks report over such timings.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace tistsl::pipeline {

// Wall time of every call of one stage.
struct StageTiming {
  std::string name;             // registry name ("source", "st-cfm" for the graph's own)
  std::string kind;             // kind_name() of the stage, or "graph"
  std::vector<double> seconds;  // one per call, in completion order
  double median() const;        // seconds, 0 without calls
  double p90() const;           // seconds, nearest rank
  double total() const;         // seconds
};

struct RunReport {
  std::size_t frames = 0;         // frames that went through the last sink
  double seconds = 0.0;           // wall time of the graph
  std::size_t max_in_flight = 0;  // most frames inside the limiter at once
  std::vector<StageTiming> stages;
  double fps() const { return seconds > 0.0 ? static_cast<double>(frames) / seconds : 0.0; }
};

// The nearest-rank percentile: the smallest value with at least `fraction` of the values at or
// below it (0.5: the lower median). 0 for no values.
double nearest_rank(std::vector<double> values, double fraction);

// Peak resident set size of this process so far (VmHWM), MiB; 0 where /proc is absent.
double peak_rss_mb();

}  // namespace tistsl::pipeline
