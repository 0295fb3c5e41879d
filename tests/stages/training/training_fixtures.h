// Tiny trainers and batches for the training tests: the small preset, 64x96 inputs, 2 iterations.
#pragma once

#include <torch/torch.h>

#include "stages/training/trainer.h"

namespace tistsl::stages::testing {

constexpr int64_t kIters = 2;

// A student of the small preset from a fixed seed; fusion optionally moved off identity so that
// FVP, BVP and IP differ.
inline model::TisStereo tiny_student(uint64_t seed = 0, bool perturb_fusion = true) {
  torch::manual_seed(seed);
  model::TisStereo student(model::TisOptions::small());
  if (perturb_fusion) {
    torch::NoGradGuard no_grad;
    for (auto& item : student->named_parameters()) {
      if (item.key().rfind("fusion.", 0) == 0) {
        item.value().add_(torch::randn_like(item.value()) * 0.05);
      }
    }
  }
  return student;
}

inline TrainerOptions tiny_options(TrainingStage stage) {
  TrainerOptions options;
  options.stage = stage;
  options.iters = kIters;
  options.steps = 10;
  options.lr = 1e-3;
  options.momentum = 0.9;
  return options;
}

// Random images in 0..255 and a smooth positive disparity, B = 1, clips of `frames`.
inline TrainingBatch tiny_batch(uint64_t seed, int64_t frames = 2) {
  torch::manual_seed(seed);
  TrainingBatch batch;
  batch.pairs.left = torch::rand({1, 3, 64, 96}) * 255;
  batch.pairs.right = torch::rand({1, 3, 64, 96}) * 255;
  batch.pairs.disparity = torch::linspace(2, 12, 96).view({1, 1, 1, 96}).expand({1, 1, 64, 96});
  batch.pairs.disparity = batch.pairs.disparity.contiguous();
  batch.pairs.valid = torch::ones({1, 1, 64, 96});
  batch.clips.teacher_left = torch::rand({frames, 1, 3, 64, 96}) * 255;
  batch.clips.teacher_right = torch::rand({frames, 1, 3, 64, 96}) * 255;
  batch.clips.student_left = (batch.clips.teacher_left * 0.9 + 10).clamp(0, 255);
  batch.clips.student_right = (batch.clips.teacher_right * 0.9 + 10).clamp(0, 255);
  return batch;
}

inline double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

}  // namespace tistsl::stages::testing
