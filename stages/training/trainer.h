// One training step of each stage, split into the parts that a concurrent V2V graph and a
// data-parallel wrapper need to call separately:
//   - teacher passes: teacher_predict(clip, mode), IP for I2V, FVP and BVP for V2V;
//   - targets: i2v_targets / v2v_targets (ST-CFM) from the passes' outputs;
//   - student update: student_update(batch, targets), i.e. loss, backward, gradient_hook,
//     gradient clipping, AdamW at the one-cycle learning rate, schedule step;
//   - EMA: update_teacher().
// step() runs them in that order. Pretraining has no teacher.
//
// The student trains as IGEV does: train() with BatchNorm2d frozen (freeze_bn). The teacher runs
// in eval() mode under torch::NoGradGuard, so its passes never write to it: concurrent teacher
// passes are safe with each other, but not with update_teacher(). Everything else is
// single-threaded. Tensors live on the trainer's device.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/loss.h"
#include "model/tis_stereo.h"
#include "stages/training/augmentation.h"
#include "stages/training/one_cycle.h"
#include "stages/training/train_config.h"

namespace tistsl::stages {

struct TrainerOptions {
  // The defaults are TrainConfig's (trainer_options copies a validated one).
  TrainingStage stage = TrainingStage::kPretrain;
  int64_t iters = TrainConfig().iters;  // GRU iterations of student and teacher passes
  double lr = TrainConfig().lr;         // one-cycle peak learning rate
  int64_t steps = TrainConfig().steps;  // training steps; the cycle is steps + 100 long (IGEV)
  double weight_decay = TrainConfig().weight_decay;  // AdamW (IGEV)
  double adam_eps = 1e-8;                            // AdamW (IGEV)
  double grad_clip = 1.0;                            // gradient-norm clip (IGEV)
  double momentum = TrainConfig().momentum;          // EMA momentum of the teacher
  // The temporal fusion starts at identity (zero weight on the neighbour's state) and AdamW moves
  // a weight by at most about lr per step, so a short stage cannot take it far: its parameters
  // form their own group at fusion_lr_scale * lr.
  double fusion_lr_scale = TrainConfig().fusion_lr_scale;
  double eps = TrainConfig().eps;          // ST-CFM sharpness, 1/px
  double tau = TrainConfig().tau;          // ST-CFM threshold, px
  bool no_video = TrainConfig().no_video;  // I2V: no clip term
  bool no_fvp = TrainConfig().no_fvp;      // the student's clip term in IP mode
  bool no_stcfm = TrainConfig().no_stcfm;  // V2V: W = 1 (and no BVP pass)
  // Any stage: the student also runs its clip mode on clips that end at a labelled frame
  // (TrainingBatch::keyframes) and learns from their ground truth, so that the fusion learns
  // from exact labels what the neighbour's state is worth (not in the paper; see train_config.h).
  bool keyframe_clips = TrainConfig().keyframe_clips;
  // I2V/V2V: BatchNorm3d's running statistics follow the student's batches (IGEV) instead of
  // staying at the initial weights' (TisStereo::hold_batchnorm3d_statistics; train_config.h).
  bool update_bn_statistics = TrainConfig().update_bn_statistics;
  torch::Device device = torch::kCPU;
};

// The group a student parameter belongs to for logging and learning rates, from its name:
// "fusion" (temporal fusion), "gru" (update block and context-to-GRU convolutions), "context"
// (cnet), "feature" (trunk, stems, descriptor), "volume" (cost volume stem, attention, hourglass,
// classifier), "upsample" (superpixel heads).
std::string module_group_of(const std::string& parameter_name);

// TrainerOptions of a validated TrainConfig.
TrainerOptions trainer_options(const TrainConfig& config, torch::Device device);

// Labelled pairs: images [B,3,H,W] RGB 0..255, disparity and validity [B,1,H,W].
struct PairBatch {
  torch::Tensor left, right, disparity, valid;
};

// Clips [T,B,3,H,W] RGB 0..255: the teacher's clean views and the student's augmented ones;
// ground truth disparity and validity [T,B,1,H,W] of the same crops (zero where none).
struct ClipBatch {
  torch::Tensor teacher_left, teacher_right, student_left, student_right;
  torch::Tensor disparity, valid;
  // A full-frame teacher (AugmentOptions::full_frame_teacher) leaves teacher_left/right
  // undefined: each sample's whole frames, [T,1,3,H,W] (the videos of one batch may differ in
  // size), and the crop that made its student view, which the teacher's prediction is cut to.
  std::vector<torch::Tensor> whole_left, whole_right;
  std::vector<SpatialDraw> crops;
};

// What a step consumes; the parts the stage does not use stay undefined.
struct TrainingBatch {
  PairBatch pairs;      // pretrain, I2V
  ClipBatch clips;      // I2V (unless no_video), V2V
  ClipBatch keyframes;  // with keyframe_clips: clips that end at a labelled frame
};

// Augmented cv::Mat samples -> tensors on `device` (empty vectors -> undefined tensors).
TrainingBatch make_batch(const std::vector<TrainingPair>& pairs,
                         const std::vector<TrainingClip>& clips, torch::Device device,
                         const std::vector<TrainingClip>& keyframe_clips = {});

// The student's targets for the clip term: one disparity [B,1,H,W] per frame and, in V2V with
// ST-CFM, one weight map per frame.
struct TeacherTargets {
  std::vector<torch::Tensor> disparity;
  std::vector<torch::Tensor> weight;
  std::optional<double> mean_confidence;  // mean of every W
};

// The student's loss and its terms (0-d tensors; image/video/keyframe are zeros when absent).
struct LossTerms {
  torch::Tensor total, image, video, keyframe;
  std::optional<double> epe;  // student on the labelled pairs, px
};

struct StepResult {
  double loss = 0, image_loss = 0, video_loss = 0, keyframe_loss = 0;
  bool has_keyframe_loss = false;  // the step had keyframe clips
  double grad_norm = 0;            // before clipping
  // Per module group (module_group_of), before clipping: fusion, gru, context, feature, volume,
  // upsample.
  std::map<std::string, double> grad_norms;
  double lr = 0;  // the learning rate this step used
  std::optional<double> confidence, epe;
  int64_t pairs = 0;  // stereo pairs the student processed
};

class Trainer {
 public:
  // Takes the student (already initialised and on options.device); the teacher starts as its
  // copy. Throws std::invalid_argument for bad options.
  Trainer(const TrainerOptions& options, model::TisStereo student);

  // The teacher's final disparity per frame of a clip [T,B,3,H,W], in `mode`.
  std::vector<torch::Tensor> teacher_predict(const torch::Tensor& left, const torch::Tensor& right,
                                             model::Mode mode);
  // The same for a batch's clips, [B,1,h,w] per frame at the student's crop: the teacher's view
  // of the crop, or each whole frame (padded to the network's stride) cut to it.
  std::vector<torch::Tensor> teacher_predict(const ClipBatch& clips, model::Mode mode);
  // I2V: the teacher IP predictions are the pseudo labels.
  TeacherTargets i2v_targets(std::vector<torch::Tensor> teacher_ip) const;
  // V2V: teacher FVP as labels, W from FVP vs BVP (bvp ignored, W = 1, with no_stcfm).
  TeacherTargets v2v_targets(std::vector<torch::Tensor> fvp,
                             const std::vector<torch::Tensor>& bvp) const;
  // The stage's teacher passes, one after the other, and their targets (empty for pretrain).
  TeacherTargets teacher_targets(const TrainingBatch& batch);

  // The student's forward passes and the stage's loss composition (no backward).
  LossTerms student_loss(const TrainingBatch& batch, const TeacherTargets& targets);
  // One optimizer step on the student from student_loss.
  StepResult student_update(const TrainingBatch& batch, const TeacherTargets& targets);
  // EMA of the student into the teacher (no-op without a teacher).
  void update_teacher();
  // teacher_targets, student_update, update_teacher.
  StepResult step(const TrainingBatch& batch);

  // Called after backward with the student's parameters, before clipping: the place for a
  // data-parallel gradient all-reduce. Unset by default.
  std::function<void(const std::vector<torch::Tensor>&)> gradient_hook;

  const TrainerOptions& options() const { return options_; }
  bool has_teacher() const { return !teacher_.is_empty(); }
  model::TisStereo& student() { return student_; }
  model::TisStereo& teacher() { return teacher_; }
  torch::optim::AdamW& optimizer() { return optimizer_; }
  OneCycleSchedule& schedule() { return schedule_; }
  int64_t step_count() const { return schedule_.step_count(); }
  // Stereo pairs the student processes per step for a batch of `batch` and clips of `clip`.
  int64_t pairs_per_step(int64_t batch, int64_t clip) const;

 private:
  // student_loss; with `backward`, each term is back-propagated as soon as it is computed.
  LossTerms compute_loss(const TrainingBatch& batch, const TeacherTargets& targets, bool backward);
  model::Mode student_clip_mode() const;
  bool uses_pairs() const;
  bool uses_clips() const;

  TrainerOptions options_;
  model::TisStereo student_;
  model::TisStereo teacher_{nullptr};
  torch::optim::AdamW optimizer_;
  OneCycleSchedule schedule_;
  model::SequenceLossOptions loss_options_;
};

}  // namespace tistsl::stages
