#include "stages/synth/procedural_noise.h"

#include <cmath>

namespace tistsl::stages {

namespace {

// A 64-bit avalanche mix (multiply and xor-shift rounds): every input bit flips about half the
// output bits, so neighbouring lattice points get unrelated values.
uint64_t mix64(uint64_t z) {
  z ^= z >> 30;
  z *= 0xBF58476D1CE4E5B9ull;
  z ^= z >> 27;
  z *= 0x94D049BB133111EBull;
  z ^= z >> 31;
  return z;
}

double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
double fade_slope(double t) { return 30.0 * t * t * (t * (t - 2.0) + 1.0); }

}  // namespace

double ValueNoise::lattice(int64_t ix, int64_t iy) const {
  const uint64_t key = seed_ + 0x9E3779B97F4A7C15ull * static_cast<uint64_t>(ix) +
                       0xC2B2AE3D27D4EB4Full * static_cast<uint64_t>(iy);
  return static_cast<double>(mix64(key) >> 11) * 0x1.0p-53;
}

double ValueNoise::at(double x, double y, double* gradient) const {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx);
  const auto iy = static_cast<int64_t>(fy);
  const double a = lattice(ix, iy), b = lattice(ix + 1, iy);
  const double c = lattice(ix, iy + 1), d = lattice(ix + 1, iy + 1);
  const double tx = fade(x - fx);
  const double ty = fade(y - fy);
  const double top = a + tx * (b - a);
  const double bottom = c + tx * (d - c);
  if (gradient != nullptr) {
    gradient[0] = fade_slope(x - fx) * ((b - a) + ty * ((d - c) - (b - a)));
    gradient[1] = fade_slope(y - fy) * (bottom - top);
  }
  return top + ty * (bottom - top);
}

double ValueNoise::fractal(double x, double y, int octaves, double gain, double* gradient) const {
  // Each octave is rotated by a further ~34 degrees and offset, so that the lattice axes of the
  // octaves do not line up into visible horizontal and vertical structure. (rx, ry) = M (x, y)
  // with M = [m0 m1; m2 m3] the accumulated rotation, which carries gradients back.
  const double c = std::cos(0.6), s = std::sin(0.6);
  double m0 = 1.0, m1 = 0.0, m2 = 0.0, m3 = 1.0;
  double sum = 0.0, weight = 1.0, total = 0.0, frequency = 1.0;
  if (gradient != nullptr) gradient[0] = gradient[1] = 0.0;
  for (int i = 0; i < octaves; ++i) {
    const double rx = m0 * x + m1 * y, ry = m2 * x + m3 * y;
    double g[2];
    sum += weight * at(rx * frequency + 17.31 * i, ry * frequency - 9.73 * i,
                       gradient != nullptr ? g : nullptr);
    if (gradient != nullptr) {
      gradient[0] += weight * frequency * (g[0] * m0 + g[1] * m2);
      gradient[1] += weight * frequency * (g[0] * m1 + g[1] * m3);
    }
    const double n0 = c * m0 - s * m2, n1 = c * m1 - s * m3;
    m2 = s * m0 + c * m2;
    m3 = s * m1 + c * m3;
    m0 = n0;
    m1 = n1;
    total += weight;
    weight *= gain;
    frequency *= 2.0;
  }
  if (gradient != nullptr) {
    gradient[0] /= total;
    gradient[1] /= total;
  }
  return sum / total;
}

}  // namespace tistsl::stages
