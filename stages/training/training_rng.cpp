#include "stages/training/training_rng.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace tistsl::stages {

TrainingRng::TrainingRng(uint64_t seed) : engine_(seed) {}

double TrainingRng::uniform(double low, double high) {
  // 53 random mantissa bits -> [0, 1).
  const double unit = static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
  return high <= low ? low : low + unit * (high - low);
}

int64_t TrainingRng::integer(int64_t low, int64_t high) {
  if (high <= low) {
    throw std::invalid_argument("random integer range [" + std::to_string(low) + ", " +
                                std::to_string(high) + ") is empty");
  }
  const uint64_t span = static_cast<uint64_t>(high - low);
  // Rejection sampling keeps the draw exactly uniform.
  const uint64_t limit = UINT64_MAX - UINT64_MAX % span;
  uint64_t value = engine_();
  while (value >= limit) value = engine_();
  return low + static_cast<int64_t>(value % span);
}

bool TrainingRng::chance(double p) { return uniform(0.0, 1.0) < p; }

std::vector<int> TrainingRng::permutation(int n) {
  std::vector<int> order(static_cast<size_t>(std::max(n, 0)));
  std::iota(order.begin(), order.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[integer(0, i + 1)]);
  return order;
}

std::string TrainingRng::state() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

void TrainingRng::set_state(const std::string& text) {
  std::istringstream in(text);
  std::mt19937_64 engine;
  in >> engine;
  if (in.fail()) throw std::invalid_argument("training random state is not a mt19937_64 state");
  engine_ = engine;
}

}  // namespace tistsl::stages
