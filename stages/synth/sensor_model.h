// What the camera does to the light after the scene: vignetting, exposure and white-balance
// flicker, read and shot noise, and 8-bit quantisation. Random per frame and per view, but a
// pure function of (seed, frame, view, pixel), so frames render in any order, on any number of
// threads, to the same bytes.
//
// Immutable after construction: thread-safe.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "stages/synth/synth_options.h"

namespace tistsl::stages {

class SensorModel {
 public:
  SensorModel(const SynthOptions& options, uint64_t seed);

  // The view's image (CV_64FC3 linear grey levels, BGR) as the sensor records it, CV_8UC3.
  // view: 0 = left, 1 = right. With every option at its default this is saturate_cast alone.
  cv::Mat expose(const cv::Mat& radiance, int frame, int view) const;

  // Per-channel gain (B, G, R) of frame `frame` in `view`: exposure times white balance.
  cv::Vec3d gain(int frame, int view) const;

 private:
  double normal(uint64_t key) const;  // a standard normal number, a pure function of key

  SynthOptions options_;
  uint64_t seed_;
};

// A standard normal number from a 64-bit key (two hashed uniforms, Box-Muller): the synth's
// source of per-pixel and per-frame randomness.
double hashed_normal(uint64_t key);
// A 64-bit key from parts, each part changing about half the bits.
uint64_t hash_key(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0);

}  // namespace tistsl::stages
