// The random generator of training: data sampling and augmentation draw from it, in the main
// thread, so a run is a pure function of its seed and a checkpoint can resume the draws exactly.
//
// A 64-bit Mersenne twister with its own distributions (std:: distributions are
// implementation-defined), whose whole state round-trips through text. Not thread-safe.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace tistsl::stages {

class TrainingRng {
 public:
  explicit TrainingRng(uint64_t seed = 0);

  // Uniform in [low, high); low when high <= low.
  double uniform(double low, double high);
  // Uniform integer in [low, high) (numpy's randint); throws std::invalid_argument when high <=
  // low.
  int64_t integer(int64_t low, int64_t high);
  // True with probability p (uniform(0, 1) < p).
  bool chance(double p);
  // A uniformly random permutation of 0..n-1.
  std::vector<int> permutation(int n);

  // The full generator state as text, and back. set_state throws std::invalid_argument naming the
  // rule when the text is not a state written by state().
  std::string state() const;
  void set_state(const std::string& text);

 private:
  std::mt19937_64 engine_;
};

}  // namespace tistsl::stages
