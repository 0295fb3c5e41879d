// Training checkpoints: one safetensors file (model/safetensors.h) that holds everything a run
// needs to continue exactly:
//   student.<key>, teacher.<key>      model states (named_state; teacher absent in pretraining)
//   adamw.exp_avg.<name>, adamw.exp_avg_sq.<name>, adamw.step.<name> (I64 [1])
//                                     AdamW state of every student parameter that has one
//   rng.torch                         LibTorch's CPU generator state (U8)
//   __metadata__: format "tistsl-training-checkpoint", version "1", stage, step (optimizer steps
//                 done = one-cycle step count), identity (training_identity_json), rng (the
//                 TrainingRng state), max_disp / corr_levels / corr_radius of the network.
// Written atomically (temporary file + rename), so the final name never holds a partial file.
// Not thread-safe with respect to the trainer: nothing may train while saving or restoring.
#pragma once

#include <cstdint>
#include <string>

#include "model/safetensors.h"
#include "stages/training/trainer.h"

namespace tistsl::stages {

// What a checkpoint carries besides the trainer.
struct CheckpointInfo {
  std::string identity;   // training_identity_json of the run
  std::string rng_state;  // TrainingRng::state()
};

void save_checkpoint(const std::string& path, Trainer& trainer, const CheckpointInfo& info);

// A checkpoint read but not yet applied, so its identity can be checked first.
struct LoadedCheckpoint {
  std::string path;
  CheckpointInfo info;
  std::string stage;
  int64_t step = 0;
  model::SafetensorsFile file;
};

// Throws std::runtime_error("checkpoint 'PATH': ...") when the file is not a training checkpoint.
LoadedCheckpoint read_checkpoint(const std::string& path);

// Restores student, teacher, AdamW state, the schedule's step and LibTorch's CPU generator.
// Throws std::runtime_error naming the file and the first problem (another stage, missing or
// misshapen tensors); the trainer is unusable after a failed restore.
void restore_checkpoint(const LoadedCheckpoint& checkpoint, Trainer& trainer);

// Exports a model's weights for `tistsl predict --weights` / infer: save_weights with the
// architecture metadata options_from_weights reads, plus `extra` metadata.
void export_weights(const std::string& path, model::TisStereo& model,
                    const std::map<std::string, std::string>& extra = {});

}  // namespace tistsl::stages
