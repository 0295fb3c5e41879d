#include "stages/training/train_run.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "model/weights.h"
#include "stages/io/binary_file.h"
#include "stages/network/network_loading.h"
#include "stages/training/checkpoint.h"
#include "stages/training/data_parallel.h"
#include "stages/training/trainer.h"
#include "stages/training/training_data.h"
#include "stages/training/training_log.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RunFiles {
  std::string checkpoint, log, config, student, teacher, weights, plot;
};

RunFiles run_files(const std::string& out) {
  const fs::path dir(out);
  return {(dir / "checkpoint.safetensors").string(),
          (dir / "train_log.jsonl").string(),
          (dir / "train.json").string(),
          (dir / "student.safetensors").string(),
          (dir / "teacher.safetensors").string(),
          (dir / "weights.safetensors").string(),
          (dir / "train_curves.png").string()};
}

model::TisOptions architecture(const TrainConfig& config) {
  model::TisOptions options = !config.preset.empty() ? model::TisOptions::preset(config.preset)
                              : !config.init.empty() ? options_from_weights(config.init)
                                                     : model::TisOptions::official();
  if (config.warm_start >= 0) options.warm_start = config.warm_start;
  if (config.temporal_filter >= 0) options.temporal_filter = config.temporal_filter;
  if (config.temporal_filter_px > 0) options.temporal_filter_px = config.temporal_filter_px;
  return options;
}

model::TisStereo make_student(const TrainConfig& config, torch::Device device) {
  torch::manual_seed(config.seed);  // the random initialisation of what --init does not cover
  model::TisStereo student(architecture(config));
  if (!config.init.empty()) model::load_weights(*student, config.init);
  if (config.float64) {
    student->to(device, torch::kDouble);
  } else {
    student->to(device);
  }
  return student;
}

void check_run_directory(const TrainConfig& config, const RunFiles& files) {
  std::error_code error;
  const bool has_checkpoint = fs::exists(files.checkpoint, error);
  if (config.resume && !has_checkpoint) {
    throw std::runtime_error("run directory '" + config.out + "': no checkpoint.safetensors to " +
                             "--resume from");
  }
  if (!config.resume && has_checkpoint) {
    throw std::runtime_error("run directory '" + config.out + "' already holds a checkpoint; " +
                             "pass --resume to continue it or choose another --out");
  }
  fs::create_directories(config.out, error);
  if (error) {
    throw std::runtime_error("run directory '" + config.out + "': cannot create (" +
                             error.message() + ")");
  }
}

void check_data(const Dataset& dataset, const TrainingSampler& sampler, const Trainer& trainer,
                const TrainConfig& config) {
  const TrainerOptions& o = trainer.options();
  if (o.stage != TrainingStage::kV2V && sampler.labelled_count() == 0) {
    throw std::runtime_error("training data '" + dataset.root + "': no frame has ground-truth " +
                             "disparity, which --stage " + config.stage + " needs");
  }
  const bool needs_clips =
      o.stage == TrainingStage::kV2V || (o.stage == TrainingStage::kI2V && !o.no_video);
  if (o.keyframe_clips && sampler.keyframe_clip_count() == 0) {
    throw std::runtime_error("training data '" + dataset.root + "': no labelled frame lies in a " +
                             "sequence of " + std::to_string(config.clip) +
                             " frames, which --keyframe-clips needs");
  }
  if (needs_clips && sampler.clip_count() == 0) {
    throw std::runtime_error("training data '" + dataset.root + "': no sequence has " +
                             std::to_string(config.clip) + " frames for --clip " +
                             std::to_string(config.clip));
  }
}

void write_config(const RunFiles& files, const TrainConfig& config, const Dataset& dataset,
                  const model::TisOptions& options) {
  nlohmann::json json = nlohmann::json::parse(training_identity_json(config));
  json["data_summary"] = describe(dataset);
  json["device"] = config.device;
  json["threads"] = config.threads;
  json["architecture"] = {{"hidden_dims", options.hidden_dims},
                          {"n_gru_layers", options.n_gru_layers},
                          {"max_disp", options.max_disp},
                          {"corr_levels", options.corr_levels},
                          {"corr_radius", options.corr_radius},
                          {"warm_start", options.warm_start},
                          {"temporal_filter", options.temporal_filter},
                          {"temporal_filter_px", options.temporal_filter_px}};
  const std::string text = json.dump(2) + "\n";
  write_binary_file_atomic(files.config, "training config", text.data(), text.size());
}

std::string duration_text(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char text[32];
  std::snprintf(text, sizeof(text), "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  return text;
}

void print_progress(std::ostream& out, const StepRecord& r, int64_t last, double eta) {
  char line[256];
  std::snprintf(line, sizeof(line),
                "step %lld/%lld  loss %.4f (image %.4f, video %.4f)  lr %.3g  %.2f pairs/s",
                static_cast<long long>(r.step), static_cast<long long>(last), r.loss, r.image_loss,
                r.video_loss, r.lr, r.pairs_per_second);
  out << line;
  if (r.keyframe_loss) out << "  keyframe " << *r.keyframe_loss;
  if (r.confidence) out << "  W " << *r.confidence;
  if (r.epe) out << "  epe " << *r.epe;
  out << "  ETA " << duration_text(eta) << std::endl;
}

StepRecord record_of(const StepResult& result, int64_t step, double seconds) {
  StepRecord r;
  r.step = step;
  r.loss = result.loss;
  r.image_loss = result.image_loss;
  r.video_loss = result.video_loss;
  if (result.has_keyframe_loss) r.keyframe_loss = result.keyframe_loss;
  r.lr = result.lr;
  r.confidence = result.confidence;
  r.epe = result.epe;
  r.grad_norm = result.grad_norm;
  r.grad_norms = result.grad_norms;
  r.seconds = seconds;
  r.pairs_per_second = seconds > 0 ? static_cast<double>(result.pairs) / seconds : 0.0;
  return r;
}

void export_run(const RunFiles& files, Trainer& trainer, const TrainConfig& config) {
  const std::map<std::string, std::string> extra{{"stage", config.stage},
                                                 {"steps", std::to_string(config.steps)}};
  export_weights(files.student, trainer.student(), extra);
  if (trainer.has_teacher()) export_weights(files.teacher, trainer.teacher(), extra);
  export_weights(files.weights, trainer.has_teacher() ? trainer.teacher() : trainer.student(),
                 extra);
}

TrainingBatch in_float64(TrainingBatch batch) {
  for (torch::Tensor* t :
       {&batch.pairs.left, &batch.pairs.right, &batch.pairs.disparity, &batch.pairs.valid,
        &batch.clips.teacher_left, &batch.clips.teacher_right, &batch.clips.student_left,
        &batch.clips.student_right, &batch.keyframes.student_left, &batch.keyframes.student_right,
        &batch.keyframes.disparity, &batch.keyframes.valid}) {
    if (t->defined()) *t = t->to(torch::kDouble);
  }
  for (std::vector<torch::Tensor>* views : {&batch.clips.whole_left, &batch.clips.whole_right}) {
    for (torch::Tensor& t : *views) t = t.to(torch::kDouble);
  }
  return batch;
}

// Everything a run holds between its steps.
struct Run {
  const TrainConfig& config;
  RunFiles files;
  torch::Device device;
  Trainer trainer;
  TrainingRng rng;
  Dataset dataset;
  TrainingSampler sampler;
  AugmentOptions augment;
  std::size_t pairs_per_batch = 0;                   // labelled pairs drawn per step
  std::size_t clips_per_batch = 0;                   // clips drawn per step
  std::size_t keyframe_clips_per_batch = 0;          // keyframe clips drawn per step
  std::unique_ptr<DataParallel> parallel = nullptr;  // with --world-size > 1
};

std::unique_ptr<Run> open_run(const TrainConfig& config) {
  const RunFiles files = run_files(config.out);
  check_run_directory(config, files);
  const torch::Device device = parse_device(config.device);
  Dataset dataset = open_training_data(config.data, config.dataset);
  TrainingSampler sampler(dataset, static_cast<std::size_t>(config.clip));
  auto run = std::unique_ptr<Run>(new Run{
      config, files, device, Trainer(trainer_options(config, device), make_student(config, device)),
      TrainingRng(config.seed), std::move(dataset), std::move(sampler), augment_options(config)});
  if (config.resume) {
    const LoadedCheckpoint checkpoint = read_checkpoint(files.checkpoint);
    check_resumable(checkpoint.info.identity, config, files.checkpoint);
    restore_checkpoint(checkpoint, run->trainer);
    run->rng.set_state(checkpoint.info.rng_state);
  }
  check_data(run->dataset, run->sampler, run->trainer, config);
  if (config.rank == 0) {
    write_config(files, config, run->dataset, run->trainer.student()->options());
  }
  const TrainingStage stage = run->trainer.options().stage;
  const auto batch = static_cast<std::size_t>(config.batch);
  run->pairs_per_batch = stage == TrainingStage::kV2V ? 0 : batch;
  run->clips_per_batch = stage == TrainingStage::kPretrain || config.no_video ? 0 : batch;
  run->keyframe_clips_per_batch = config.keyframe_clips ? batch : 0;
  if (config.world_size > 1) {
    run->parallel = std::make_unique<DataParallel>(
        DataParallelOptions{config.world_size, config.rank, config.dist_store, config.dist_timeout},
        device);
    attach_data_parallel(*run->parallel, run->trainer);
  }
  return run;
}

// The run, its log and its summary as the step loop sees them.
class RunSteps final : public TrainingSteps {
 public:
  // `log`: null on ranks other than 0, which write no files.
  RunSteps(Run& run, TrainingLog* log, TrainSummary& summary, std::ostream& progress, int64_t stop)
      : run_(run), log_(log), summary_(summary), progress_(progress), stop_(stop) {}

  const TrainConfig& config() const override { return run_.config; }
  Trainer& trainer() override { return run_.trainer; }
  int64_t stop_step() const override { return stop_; }
  int64_t pairs() const { return pairs_; }

  DrawnBatch draw() override {
    DrawnBatch drawn;
    drawn.batch =
        make_batch(draw_pairs(run_.dataset, run_.sampler, run_.rng,
                              batch_shard(run_.pairs_per_batch, run_.config.rank), run_.augment),
                   draw_clips(run_.dataset, run_.sampler, run_.rng,
                              batch_shard(run_.clips_per_batch, run_.config.rank), run_.augment),
                   run_.device,
                   draw_keyframe_clips(run_.dataset, run_.sampler, run_.rng,
                                       batch_shard(run_.keyframe_clips_per_batch, run_.config.rank),
                                       run_.augment));
    if (run_.config.float64) drawn.batch = in_float64(std::move(drawn.batch));
    drawn.rng_state = run_.rng.state();
    return drawn;
  }

  void finish_step(const StepResult& local, double seconds, const std::string& rng_state) override {
    StepResult result = local;
    if (run_.parallel) reduce_step_result(*run_.parallel, result);  // the global batch's numbers
    const StepRecord record = record_of(result, run_.trainer.step_count(), seconds);
    pairs_ += result.pairs;
    summary_.seconds += record.seconds;
    summary_.final_loss = record.loss;
    if (log_ == nullptr) return;  // rank 0 alone logs, prints and checkpoints
    log_->append(record);
    const int64_t step = record.step;
    if (step % run_.config.log_every == 0 || step == stop_) {
      const double per_step = summary_.seconds / static_cast<double>(step - summary_.first_step);
      print_progress(progress_, record, stop_, per_step * static_cast<double>(stop_ - step));
    }
    if (step % run_.config.checkpoint_every == 0 || step == stop_) {
      save_checkpoint(run_.files.checkpoint, run_.trainer,
                      {training_identity_json(run_.config), rng_state});
    }
  }

 private:
  Run& run_;
  TrainingLog* log_;
  TrainSummary& summary_;
  std::ostream& progress_;
  int64_t stop_;
  int64_t pairs_ = 0;
};

}  // namespace

void run_sequential_steps(TrainingSteps& steps) {
  Trainer& trainer = steps.trainer();
  while (trainer.step_count() < steps.stop_step()) {
    const auto start = Clock::now();
    const DrawnBatch drawn = steps.draw();
    const StepResult result = trainer.step(drawn.batch);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    steps.finish_step(result, seconds, drawn.rng_state);
  }
}

TrainSummary run_training(const TrainConfig& config, std::ostream& progress, const StepLoop& loop) {
  validate(config);
  const std::unique_ptr<Run> run = open_run(config);
  Trainer& trainer = run->trainer;
  std::optional<TrainingLog> log;
  if (config.rank == 0) log.emplace(run->files.log, trainer.step_count());
  progress << "training " << config.stage << " on " << describe(run->dataset) << ", from step "
           << trainer.step_count() << std::endl;
  TrainSummary summary;
  summary.first_step = trainer.step_count();
  const int64_t stop = config.stop_after > 0 ? config.stop_after : config.steps;
  RunSteps steps(*run, log ? &*log : nullptr, summary, progress, stop);
  (loop ? loop : StepLoop(run_sequential_steps))(steps);
  summary.last_step = trainer.step_count();
  summary.pairs_per_second =
      summary.seconds > 0 ? static_cast<double>(steps.pairs()) / summary.seconds : 0;
  if (summary.last_step == config.steps) {
    if (log) export_run(run->files, trainer, config);
    summary.weights = run->files.weights;
  }
  if (log) write_training_plot(run->files.plot, log->records());
  return summary;
}

}  // namespace tistsl::stages
