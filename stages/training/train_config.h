// The configuration of one `tistsl train` run, its validation and its JSON form (kept in
// checkpoints, so that --resume refuses to continue a run under different settings).
//
// Stateless functions, thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stages/training/augmentation.h"

namespace tistsl::stages {

// Paper Sec. III-B/C: supervised IP pretraining, then the two teacher-student stages.
enum class TrainingStage { kPretrain, kI2V, kV2V };

// "pretrain", "i2v", "v2v"; throws std::invalid_argument naming the accepted stages otherwise.
TrainingStage parse_training_stage(const std::string& name);
std::string stage_name(TrainingStage stage);

struct TrainConfig {
  std::string stage = "pretrain";  // pretrain | i2v | v2v
  std::vector<std::string> data;   // training folders (datasets or stereo video directories)
  std::string dataset = "auto";    // kind of every folder (training_data_kinds())
  std::string out;                 // run directory
  std::string init;                // initial weights of student and teacher; empty = random
  std::string preset;              // architecture; empty = that of --init, else "official"
  double warm_start = -1.0;        // TisOptions::warm_start; -1 = the architecture's own
  int64_t steps = 1000;            // optimizer steps of the whole run
  int64_t batch = 4;               // labelled pairs and clips per step (paper: 4)
  int64_t clip = 4;                // frames per clip (paper: 4)
  int crop_height = 256;           // training crop, px, multiple of 32
  int crop_width = 320;            // px, multiple of 32
  int64_t iters = 22;              // GRU iterations in training (paper: 22)
  double lr = 2e-4;                // one-cycle peak learning rate (paper: 2e-4)
  double weight_decay = 1e-5;      // AdamW weight decay (IGEV: 1e-5)
  double momentum = 0.999;         // EMA momentum of the teacher
  double fusion_lr_scale = 1.0;    // the temporal fusion's learning rate, times lr (see trainer.h)
  double eps = 10.0;               // ST-CFM sharpness, 1/px (paper: 10)
  double tau = 1.0;                // ST-CFM threshold, px (paper: 1)
  bool no_video = false;           // I2V without the clip term (Table III row 1)
  bool no_fvp = false;             // the student's clip term in IP mode instead of FVP (row 2)
  bool no_stcfm = false;           // V2V with W = 1 (row 4)
  bool augment = true;             // IGEV's augmentation; false: a plain random crop only
  bool frame_augment = false;      // clips: a photometric draw per student frame (augmentation.h)
  // Not in the paper: each step also runs the student's clip mode on `batch` clips that end at a
  // labelled frame (training_data.h KeyframeClip) against their ground truth. In the paper's
  // recipe the fusion only ever learns from pseudo labels of the image mode, which carry no
  // reason to use the neighbour's state; this term gives it the exact labels of the keyframes.
  bool keyframe_clips = false;
  // Not in the paper: the teacher predicts each clip frame whole and its pseudo labels are cut
  // to the student's crop (AugmentOptions::full_frame_teacher), instead of predicting the crop.
  bool full_frame_teacher = false;
  // I2V and V2V hold BatchNorm3d's running statistics at those of --init (TisStereo::
  // hold_batchnorm3d_statistics); true lets them follow the student's batches, as IGEV's
  // training does. Pretraining always updates them. A decision, not in the paper: at batch 1
  // the running statistics of a 60-step stage are those of its last few crops, and they cost the
  // video-trained student 19% of its EPE (data/weights/README.md, "Seventh pilot").
  bool update_bn_statistics = false;
  // TisOptions::temporal_filter and temporal_filter_px (FVP/BVP, not in the paper); -1 = the
  // architecture's own.
  double temporal_filter = -1.0;
  double temporal_filter_px = -1.0;
  uint64_t seed = 0;               // data order, augmentation and random initialisation
  int threads = 0;                 // LibTorch intra-op threads; 0 = every core
  std::string device = "cpu";      // cpu | cuda | cuda:N
  bool resume = false;             // continue the run in `out` from its checkpoint
  int64_t checkpoint_every = 100;  // steps between checkpoints (and one at the end)
  int64_t stop_after = 0;          // stop after this many steps (checkpoint kept); 0 = steps
  int64_t log_every = 10;          // steps between progress lines
  std::string engine = "graph";    // step loop of v2v: graph | sequential (others: sequential)
  int64_t clips_in_flight = 2;     // graph: clips between drawing and their step's end, >= 1
  // Data-parallel training (stages/training/data_parallel.h): world_size processes with `batch`
  // samples each train as one process with world_size * batch would.
  int world_size = 1;         // processes training together
  int rank = 0;               // this process, 0..world_size-1; rank 0 alone writes files
  std::string dist_store;     // "file:PATH" or "tcp:HOST:PORT" (rank 0 serves it); world_size > 1
  double dist_timeout = 600;  // s, for the rendezvous and each collective
  // Model, optimizer state and batches in float64 (several times slower): for checking the
  // arithmetic, e.g. that data-parallel ranks train as one process, where float32 rounding is
  // amplified by the network's discontinuities. Weights are exported in float32.
  bool float64 = false;
};

// Throws std::invalid_argument with one line naming the option and the rule, including the
// ablation switches that do not apply to the stage (e.g. --no-stcfm outside v2v).
void validate(const TrainConfig& config);

// The augmentation of a configuration: IGEV's (crop from the config), or with augment = false a
// plain random crop (no photometric change, scale 1 unless the image is smaller than the crop,
// no stretch, no y-jitter).
AugmentOptions augment_options(const TrainConfig& config);

// "HxW" (e.g. "256x320") -> crop_height, crop_width; throws std::invalid_argument otherwise.
void parse_crop(const std::string& text, TrainConfig& config);

// The settings that determine the trained weights, as one JSON object: the rows of
// train_fields() (train_fields.h) whose identity is kAlways, and those of kWhenChanged that are
// not at their default (world_size > 1, float64, the options added after the first pilots).
// Implemented in train_fields.cpp.
std::string training_identity_json(const TrainConfig& config);

// Throws std::runtime_error("checkpoint 'PATH': ...") naming the first setting whose value in
// `saved_identity` (training_identity_json of the run that wrote it) differs from `config`.
void check_resumable(const std::string& saved_identity, const TrainConfig& config,
                     const std::string& checkpoint_path);

}  // namespace tistsl::stages
