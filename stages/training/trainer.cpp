#include "stages/training/trainer.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "model/conv2d.h"
#include "model/ema.h"
#include "stages/network/image_tensor.h"
#include "stages/training/teacher_crop.h"
#include "stages/training/training_losses.h"

namespace tistsl::stages {

namespace {

torch::Tensor stack_images(const std::vector<cv::Mat>& images, torch::Device device) {
  std::vector<torch::Tensor> tensors;
  for (const cv::Mat& image : images) tensors.push_back(image_to_tensor(image));
  return torch::cat(tensors, 0).to(device);  // [B,3,H,W]
}

torch::Tensor stack_maps(const std::vector<cv::Mat>& maps, torch::Device device) {
  std::vector<torch::Tensor> tensors;
  for (const cv::Mat& map : maps) tensors.push_back(mat_to_disparity(map));
  return torch::cat(tensors, 0).to(device);  // [B,1,H,W]
}

// views[b][t] -> [T,B,3,H,W] (images) or [T,B,1,H,W] (maps)
torch::Tensor stack_clip(const std::vector<const std::vector<cv::Mat>*>& views,
                         torch::Device device, bool maps = false) {
  std::vector<torch::Tensor> frames;
  for (std::size_t t = 0; t < views.front()->size(); ++t) {
    std::vector<cv::Mat> batch;
    for (const auto* clip : views) batch.push_back(clip->at(t));
    frames.push_back(maps ? stack_maps(batch, device) : stack_images(batch, device));
  }
  return torch::stack(frames, 0);
}

ClipBatch stack_clips(const std::vector<TrainingClip>& clips, torch::Device device) {
  std::vector<const std::vector<cv::Mat>*> tl, tr, sl, sr, gt, valid;
  for (const TrainingClip& clip : clips) {
    tl.push_back(&clip.teacher_left);
    tr.push_back(&clip.teacher_right);
    sl.push_back(&clip.student_left);
    sr.push_back(&clip.student_right);
    gt.push_back(&clip.disparity);
    valid.push_back(&clip.valid);
  }
  ClipBatch batch;
  if (clips.front().full_frame_teacher) {
    for (const TrainingClip& clip : clips) {
      batch.whole_left.push_back(stack_clip({&clip.teacher_left}, device));
      batch.whole_right.push_back(stack_clip({&clip.teacher_right}, device));
      batch.crops.push_back(clip.spatial);
    }
  } else {
    batch.teacher_left = stack_clip(tl, device);
    batch.teacher_right = stack_clip(tr, device);
  }
  batch.student_left = stack_clip(sl, device);
  batch.student_right = stack_clip(sr, device);
  if (!clips.front().disparity.empty()) {
    batch.disparity = stack_clip(gt, device, true);
    batch.valid = stack_clip(valid, device, true);
  }
  return batch;
}

// Group 0: every parameter but the fusion's; group 1: the fusion's (fusion_lr_scale). The
// optimizer's state is keyed by parameter, so checkpoints do not depend on the grouping.
torch::optim::AdamW make_optimizer(const TrainerOptions& options, model::TisStereo& student) {
  std::vector<torch::Tensor> rest, fusion;
  for (const auto& item : student->named_parameters()) {
    (module_group_of(item.key()) == "fusion" ? fusion : rest).push_back(item.value());
  }
  const auto adamw = torch::optim::AdamWOptions(options.lr)
                         .betas({0.9, 0.999})
                         .eps(options.adam_eps)
                         .weight_decay(options.weight_decay);
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(rest, std::make_unique<torch::optim::AdamWOptions>(adamw));
  if (!fusion.empty()) {
    groups.emplace_back(fusion, std::make_unique<torch::optim::AdamWOptions>(adamw));
  }
  return torch::optim::AdamW(std::move(groups), adamw);
}

std::map<std::string, double> grad_norms_by_group(model::TisStereo& student) {
  std::map<std::string, double> squares;
  for (const auto& item : student->named_parameters()) {
    const std::string group = module_group_of(item.key());
    double& sum = squares[group];
    const torch::Tensor& grad = item.value().grad();
    if (grad.defined()) sum += grad.detach().pow(2).sum().item<double>();
  }
  for (auto& [group, sum] : squares) sum = std::sqrt(sum);
  return squares;
}

}  // namespace

std::string module_group_of(const std::string& name) {
  const auto starts = [&name](const char* prefix) { return name.rfind(prefix, 0) == 0; };
  if (starts("fusion.")) return "fusion";
  if (starts("update_block.") || starts("context_zqr_convs.")) return "gru";
  if (starts("cnet.")) return "context";
  if (starts("spx")) return "upsample";
  if (starts("corr_") || starts("cost_agg.") || starts("classifier.")) return "volume";
  return "feature";  // feature., stem_2., stem_4., conv., desc.
}

TrainerOptions trainer_options(const TrainConfig& config, torch::Device device) {
  TrainerOptions options;
  options.stage = parse_training_stage(config.stage);
  options.iters = config.iters;
  options.lr = config.lr;
  options.steps = config.steps;
  options.weight_decay = config.weight_decay;
  options.momentum = config.momentum;
  options.fusion_lr_scale = config.fusion_lr_scale;
  options.eps = config.eps;
  options.tau = config.tau;
  options.no_video = config.no_video;
  options.no_fvp = config.no_fvp;
  options.no_stcfm = config.no_stcfm;
  options.keyframe_clips = config.keyframe_clips;
  options.update_bn_statistics = config.update_bn_statistics;
  options.device = device;
  return options;
}

TrainingBatch make_batch(const std::vector<TrainingPair>& pairs,
                         const std::vector<TrainingClip>& clips, torch::Device device,
                         const std::vector<TrainingClip>& keyframe_clips) {
  TrainingBatch batch;
  if (!pairs.empty()) {
    std::vector<cv::Mat> left, right, disparity, valid;
    for (const TrainingPair& pair : pairs) {
      left.push_back(pair.left);
      right.push_back(pair.right);
      disparity.push_back(pair.disparity);
      valid.push_back(pair.valid);
    }
    batch.pairs = {stack_images(left, device), stack_images(right, device),
                   stack_maps(disparity, device), stack_maps(valid, device)};
  }
  if (!clips.empty()) batch.clips = stack_clips(clips, device);
  if (!keyframe_clips.empty()) batch.keyframes = stack_clips(keyframe_clips, device);
  return batch;
}

Trainer::Trainer(const TrainerOptions& options, model::TisStereo student)
    : options_(options),
      student_(std::move(student)),
      optimizer_(make_optimizer(options, student_)),
      schedule_({options.lr, options.steps + 100}) {
  if (options.iters < 1) throw std::invalid_argument("trainer iters must be >= 1");
  if (options.grad_clip <= 0) throw std::invalid_argument("trainer grad_clip must be > 0");
  loss_options_.max_disp = static_cast<double>(student_->options().max_disp);
  student_->train();
  student_->freeze_batchnorm2d();
  if (options.stage == TrainingStage::kPretrain) return;
  if (!options.update_bn_statistics) student_->hold_batchnorm3d_statistics();
  teacher_ = model::TisStereo(student_->options());
  // The student's device and dtype (float64 with --float64).
  teacher_->to(options.device, student_->parameters().front().scalar_type());
  model::ema_update(*teacher_, *student_, 0.0);  // an exact copy
  for (torch::Tensor& parameter : teacher_->parameters()) parameter.set_requires_grad(false);
  teacher_->eval();
}

std::vector<torch::Tensor> Trainer::teacher_predict(const torch::Tensor& left,
                                                    const torch::Tensor& right, model::Mode mode) {
  if (!has_teacher()) throw std::logic_error("teacher_predict: pretraining has no teacher");
  torch::NoGradGuard no_grad;
  // The EMA teacher changes every step: its pass runs LibTorch's convolutions (model/conv2d.h).
  const model::NoWinogradGuard no_winograd;
  std::vector<torch::Tensor> disparity;
  for (const model::Prediction& prediction :
       teacher_->forward_clip(left, right, mode, options_.iters, model::Outputs::kInference)) {
    disparity.push_back(prediction.final());
  }
  return disparity;
}

std::vector<torch::Tensor> Trainer::teacher_predict(const ClipBatch& clips, model::Mode mode) {
  if (clips.teacher_left.defined()) {
    return teacher_predict(clips.teacher_left, clips.teacher_right, mode);
  }
  if (clips.whole_left.empty() || clips.whole_left.size() != clips.crops.size()) {
    throw std::invalid_argument("teacher_predict: the clip batch has no teacher view");
  }
  const int64_t height = clips.student_left.size(3);
  const int64_t width = clips.student_left.size(4);
  std::vector<std::vector<torch::Tensor>> frames(
      static_cast<std::size_t>(clips.student_left.size(0)));
  for (std::size_t b = 0; b < clips.crops.size(); ++b) {
    const torch::Tensor& left = clips.whole_left[b];  // [T,1,3,H,W]
    const int64_t t = left.size(0);
    const Padder padder(left.size(3), left.size(4));
    const auto padded = [&](const torch::Tensor& view) {
      const torch::Tensor flat = padder.pad(view.flatten(0, 1));  // [T,3,H',W']
      return flat.view({t, 1, 3, flat.size(2), flat.size(3)});
    };
    const std::vector<torch::Tensor> whole =
        teacher_predict(padded(left), padded(clips.whole_right[b]), mode);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      frames[i].push_back(crop_prediction(padder.unpad(whole[i]), clips.crops[b], height, width));
    }
  }
  std::vector<torch::Tensor> disparity;
  for (const std::vector<torch::Tensor>& samples : frames) disparity.push_back(torch::cat(samples));
  return disparity;
}

TeacherTargets Trainer::i2v_targets(std::vector<torch::Tensor> teacher_ip) const {
  TeacherTargets targets;
  targets.disparity = std::move(teacher_ip);
  return targets;
}

TeacherTargets Trainer::v2v_targets(std::vector<torch::Tensor> fvp,
                                    const std::vector<torch::Tensor>& bvp) const {
  TeacherTargets targets;
  targets.disparity = std::move(fvp);
  if (options_.no_stcfm) return targets;
  if (bvp.size() != targets.disparity.size()) {
    throw std::invalid_argument("v2v targets: " + std::to_string(targets.disparity.size()) +
                                " FVP frames but " + std::to_string(bvp.size()) + " BVP frames");
  }
  torch::NoGradGuard no_grad;
  double sum = 0.0;
  double count = 0.0;
  for (std::size_t t = 0; t < bvp.size(); ++t) {
    targets.weight.push_back(
        st_cfm_weight(targets.disparity[t], bvp[t], options_.eps, options_.tau));
    sum += targets.weight.back().sum().item<double>();
    count += static_cast<double>(targets.weight.back().numel());
  }
  targets.mean_confidence = sum / count;
  return targets;
}

TeacherTargets Trainer::teacher_targets(const TrainingBatch& batch) {
  if (!uses_clips()) return {};
  const ClipBatch& clips = batch.clips;
  if (options_.stage == TrainingStage::kI2V) {
    return i2v_targets(teacher_predict(clips, model::Mode::kImage));
  }
  std::vector<torch::Tensor> fvp = teacher_predict(clips, model::Mode::kForward);
  std::vector<torch::Tensor> bvp;
  if (!options_.no_stcfm) bvp = teacher_predict(clips, model::Mode::kBackward);
  return v2v_targets(std::move(fvp), bvp);
}

LossTerms Trainer::student_loss(const TrainingBatch& batch, const TeacherTargets& targets) {
  return compute_loss(batch, targets, false);
}

LossTerms Trainer::compute_loss(const TrainingBatch& batch, const TeacherTargets& targets,
                                bool backward) {
  const torch::Tensor zero = torch::zeros({}, torch::TensorOptions().device(options_.device));
  LossTerms terms{zero, zero, zero, zero, std::nullopt};
  if (uses_pairs()) {
    const PairBatch& pairs = batch.pairs;
    const model::Prediction prediction =
        student_->forward(pairs.left, pairs.right, options_.iters, model::Outputs::kTraining);
    terms.image = model::sequence_loss(prediction, pairs.disparity, pairs.valid, loss_options_);
    terms.epe = mean_end_point_error(prediction.final(), pairs.disparity, pairs.valid,
                                     loss_options_.max_disp);
    // Back-propagating each term on its own frees the image graph before the clip is run:
    // the gradients add up to those of the sum, at a lower peak memory.
    if (backward) terms.image.backward();
  }
  if (uses_clips()) {
    const ClipBatch& clips = batch.clips;
    const std::vector<model::Prediction> predictions =
        student_->forward_clip(clips.student_left, clips.student_right, student_clip_mode(),
                               options_.iters, model::Outputs::kTraining);
    std::vector<torch::Tensor> visible;  // a full-frame teacher's labels the crop can match
    if (!clips.crops.empty()) {
      for (const torch::Tensor& label : targets.disparity)
        visible.push_back(visible_in_crop(label));
    }
    terms.video = clip_distillation_loss(predictions, targets.disparity, targets.weight,
                                         loss_options_, visible);
    if (backward) terms.video.backward();
  }
  const ClipBatch& keyframes = batch.keyframes;
  if (keyframes.student_left.defined()) {
    const std::vector<model::Prediction> predictions =
        student_->forward_clip(keyframes.student_left, keyframes.student_right, student_clip_mode(),
                               options_.iters, model::Outputs::kTraining);
    terms.keyframe =
        clip_ground_truth_loss(predictions, keyframes.disparity, keyframes.valid, loss_options_);
    if (backward) terms.keyframe.backward();
  }
  terms.total = backward ? terms.image.detach() + terms.video.detach() + terms.keyframe.detach()
                         : terms.image + terms.video + terms.keyframe;
  return terms;
}

StepResult Trainer::student_update(const TrainingBatch& batch, const TeacherTargets& targets) {
  // Gradients start undefined every step (set_to_none), so a resumed run matches a continuous one.
  std::vector<torch::Tensor> parameters = student_->parameters();
  for (torch::Tensor& parameter : parameters) parameter.mutable_grad() = torch::Tensor();
  const LossTerms terms = compute_loss(batch, targets, true);
  if (gradient_hook) gradient_hook(parameters);
  StepResult result;
  result.grad_norms = grad_norms_by_group(student_);
  result.grad_norm = torch::nn::utils::clip_grad_norm_(parameters, options_.grad_clip);
  result.lr = schedule_.lr();
  auto& groups = optimizer_.param_groups();
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const double scale = i == 1 ? options_.fusion_lr_scale : 1.0;
    static_cast<torch::optim::AdamWOptions&>(groups[i].options()).lr(result.lr * scale);
  }
  optimizer_.step();
  schedule_.step();
  result.loss = terms.total.item<double>();
  result.image_loss = terms.image.item<double>();
  result.video_loss = terms.video.item<double>();
  result.keyframe_loss = terms.keyframe.item<double>();
  result.has_keyframe_loss = batch.keyframes.student_left.defined();
  result.epe = terms.epe;
  result.confidence = targets.mean_confidence;
  const int64_t b = uses_pairs() ? batch.pairs.left.size(0) : batch.clips.student_left.size(1);
  const int64_t t = uses_clips() ? batch.clips.student_left.size(0) : 0;
  result.pairs = pairs_per_step(b, t);
  if (batch.keyframes.student_left.defined()) {
    result.pairs += batch.keyframes.student_left.size(0) * batch.keyframes.student_left.size(1);
  }
  return result;
}

void Trainer::update_teacher() {
  if (has_teacher()) model::ema_update(*teacher_, *student_, options_.momentum);
}

StepResult Trainer::step(const TrainingBatch& batch) {
  const TeacherTargets targets = teacher_targets(batch);
  StepResult result = student_update(batch, targets);
  update_teacher();
  return result;
}

int64_t Trainer::pairs_per_step(int64_t batch, int64_t clip) const {
  return (uses_pairs() ? batch : 0) + (uses_clips() ? batch * clip : 0);
}

model::Mode Trainer::student_clip_mode() const {
  return options_.no_fvp ? model::Mode::kImage : model::Mode::kForward;
}

bool Trainer::uses_pairs() const { return options_.stage != TrainingStage::kV2V; }

bool Trainer::uses_clips() const {
  return options_.stage == TrainingStage::kV2V ||
         (options_.stage == TrainingStage::kI2V && !options_.no_video);
}

}  // namespace tistsl::stages
