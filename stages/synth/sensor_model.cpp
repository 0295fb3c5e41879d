#include "stages/synth/sensor_model.h"

#include <cmath>

namespace tistsl::stages {

namespace {

constexpr double kPi = 3.14159265358979323846;

uint64_t mix(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double unit(uint64_t z) { return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53; }

}  // namespace

uint64_t hash_key(uint64_t a, uint64_t b, uint64_t c, uint64_t d) {
  return mix(mix(mix(mix(a) ^ b) ^ c) ^ d);
}

double hashed_normal(uint64_t key) {
  const double u1 = unit(mix(key)), u2 = unit(mix(key ^ 0x5851F42D4C957F2Dull));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

SensorModel::SensorModel(const SynthOptions& options, uint64_t seed)
    : options_(options), seed_(seed) {}

double SensorModel::normal(uint64_t key) const { return hashed_normal(hash_key(seed_, key)); }

cv::Vec3d SensorModel::gain(int frame, int view) const {
  const auto f = static_cast<uint64_t>(frame);
  // The light source flickers for both views alike; white balance drifts per sensor.
  const double exposure =
      options_.exposure * std::exp(options_.exposure_flicker * normal(hash_key(1, f)));
  cv::Vec3d g;
  for (int c = 0; c < 3; ++c) {
    const auto key = hash_key(2, f, static_cast<uint64_t>(view), static_cast<uint64_t>(c));
    g[c] = exposure * std::exp(options_.white_balance_flicker * normal(key));
  }
  return g;
}

cv::Mat SensorModel::expose(const cv::Mat& radiance, int frame, int view) const {
  const cv::Vec3d g = gain(frame, view);
  const double cx = 0.5 * (radiance.cols - 1), cy = 0.5 * (radiance.rows - 1);
  const double corner2 = cx * cx + cy * cy;
  const bool noisy = options_.noise_sigma > 0.0 || options_.shot_noise > 0.0;
  cv::Mat out(radiance.size(), CV_8UC3);
  cv::parallel_for_(cv::Range(0, radiance.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      for (int x = 0; x < radiance.cols; ++x) {
        const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / corner2;
        const double shade = 1.0 - options_.vignetting * r2;
        const cv::Vec3d& in = radiance.at<cv::Vec3d>(y, x);
        cv::Vec3b& pixel = out.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          double v = in[c];
          if (options_.vignetting > 0.0) v *= shade;
          v *= g[c];
          if (noisy) {
            const double sigma =
                std::sqrt(options_.noise_sigma * options_.noise_sigma +
                          options_.shot_noise * options_.shot_noise * std::max(v, 0.0));
            const auto key =
                hash_key(3, static_cast<uint64_t>(frame) * 2 + static_cast<uint64_t>(view),
                         static_cast<uint64_t>(y) * 65536 + static_cast<uint64_t>(x),
                         static_cast<uint64_t>(c));
            v += sigma * normal(key);
          }
          pixel[c] = cv::saturate_cast<uchar>(v);
        }
      }
    }
  });
  return out;
}

}  // namespace tistsl::stages
