// Seeded random numbers and lattice value noise for the synthetic video, defined by this code
// alone: std::mt19937_64's output is fixed by the C++ standard, and the distributions and the
// noise are written out here (std:: distributions may differ between library versions), so one
// seed gives the same scene everywhere.
//
// SeededRandom is not thread-safe (it advances); ValueNoise is immutable and thread-safe.
#pragma once

#include <cstdint>
#include <random>

namespace tistsl::stages {

class SeededRandom {
 public:
  explicit SeededRandom(uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform in [low, high).
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  // -1 or +1 with equal odds.
  double sign() { return (engine_() >> 63) != 0 ? 1.0 : -1.0; }
  uint64_t bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

// Value noise on the integer lattice: a hashed value in [0, 1] at every lattice point, blended
// with a quintic fade, so the field is C2 and band-limited to wavelengths of about two lattice
// cells and more.
class ValueNoise {
 public:
  explicit ValueNoise(uint64_t seed) : seed_(seed) {}

  // In [0, 1]; lattice spacing 1 in x and y. When `gradient` is given, it receives the exact
  // derivatives (d/dx, d/dy).
  double at(double x, double y, double* gradient = nullptr) const;

  // Sum of `octaves` layers, octave i at frequency 2^i and weight gain^i, normalised to [0, 1];
  // `gradient` as for at().
  double fractal(double x, double y, int octaves, double gain, double* gradient = nullptr) const;

 private:
  double lattice(int64_t ix, int64_t iy) const;

  uint64_t seed_;
};

}  // namespace tistsl::stages
