// Per-operator time and arithmetic of LibTorch work, observed through ATen's RecordFunction.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tistsl::stages {

struct OpStat {
  std::string name;  // ATen operator, e.g. "aten::convolution"
  int64_t calls = 0;
  double seconds = 0;  // inclusive wall time (nested operators count in their callers too)
  double flop = 0;     // convolution shapes only (ConvolutionStats)
};

// While alive, records every ATen operator called by any thread and, with `count_flop`, the
// floating-point operations of convolutions (2 * MACs, transposed ones included) and batched
// matrix products outside them. Counting needs every operator's inputs, which slows LibTorch
// down several times: time with count_flop = false. One profiler at a time per process;
// construction and destruction are not thread-safe, recording is.
class OpProfiler {
 public:
  // other_shapes (with count_flop): also keep other_stats.
  explicit OpProfiler(bool count_flop, bool other_shapes = false);
  ~OpProfiler();
  OpProfiler(const OpProfiler&) = delete;
  OpProfiler& operator=(const OpProfiler&) = delete;

  // Operators sorted by decreasing time.
  std::vector<OpStat> stats() const;
  // With count_flop: one entry per convolution shape, named "conv <input sizes> * <weight
  // sizes>", with its time and arithmetic, sorted by decreasing time. Where the time of a
  // network goes, and at what rate each layer shape runs.
  std::vector<OpStat> convolution_stats() const;
  // With count_flop and other_shapes: every other operator outside convolutions, one entry per
  // name and input sizes ("aten::cat [1, 64, 64, 80] [1, 128, 64, 80]"), sorted by decreasing
  // time: which layer a copy, a concatenation or a conversion comes from.
  std::vector<OpStat> other_stats() const;
  // Floating-point operations recorded so far (convolutions and matrix products).
  double flop() const;
  void reset();

  struct State;

 private:
  uint64_t handle_;
};

}  // namespace tistsl::stages
