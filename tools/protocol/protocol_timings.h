// The wall time of every step of a protocol run (data generation, each training stage, each
// inference run), kept in OUT/timings.json so that a continued run still reports the time of the
// steps an earlier run did. Keys are the steps' output folders relative to OUT
// ("data/test/seed_3000", "train/seed_0/R2", "runs/R2_fvp/seed_0/seed_3000").
//
// timings.json: {"steps": [{"step": KEY, "wall_s": seconds}, ...]} in the order first recorded.
// Not thread-safe.
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace tistsl::tools {

struct StepTiming {
  std::string step;
  double wall_s = 0.0;
  bool this_run = false;  // measured by this run (else read from timings.json)
};

class ProtocolTimings {
 public:
  // Reads `path` when it exists; an empty path keeps the timings in memory (dry runs). Throws
  // std::runtime_error("timings 'PATH': ...") for a malformed file.
  explicit ProtocolTimings(std::string path);

  // Records a step's time (replacing an earlier one) and rewrites the file atomically.
  void record(const std::string& step, double wall_s);

  std::optional<double> wall_s(const std::string& step) const;
  const std::vector<StepTiming>& steps() const { return steps_; }

 private:
  std::string path_;
  std::vector<StepTiming> steps_;
};

// Measures the wall time from construction to seconds().
class WallClock {
 public:
  WallClock() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace tistsl::tools
