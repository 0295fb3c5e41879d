#include "stages/training/train_config.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>

namespace tistsl::stages {

namespace {

using nlohmann::json;

void require(bool ok, const std::string& rule) {
  if (!ok) throw std::invalid_argument(rule);
}

void validate_ablations(const TrainConfig& c, TrainingStage stage) {
  if (stage == TrainingStage::kPretrain) {
    require(!c.no_video && !c.no_fvp && !c.no_stcfm,
            "--no-video, --no-fvp and --no-stcfm apply to --stage i2v or v2v, not pretrain");
    require(!c.full_frame_teacher,
            "--full-frame-teacher applies to --stage i2v or v2v, not pretrain");
    require(!c.update_bn_statistics,
            "--update-bn-statistics applies to --stage i2v or v2v (pretraining always updates "
            "them)");
  } else if (stage == TrainingStage::kI2V) {
    require(!c.no_stcfm, "--no-stcfm applies to --stage v2v (I2V has no ST-CFM)");
    require(!(c.no_video && c.no_fvp), "--no-fvp changes the clip term that --no-video removes");
    require(!(c.no_video && c.keyframe_clips),
            "--keyframe-clips trains on video, which --no-video leaves out");
    require(!(c.no_video && c.full_frame_teacher),
            "--full-frame-teacher changes the video's pseudo labels, which --no-video leaves out");
  } else {
    require(!c.no_video, "--no-video applies to --stage i2v (V2V trains on video only)");
  }
}

void validate_data_parallel(const TrainConfig& c) {
  require(c.world_size >= 1, "--world-size must be >= 1, got " + std::to_string(c.world_size));
  require(c.rank >= 0 && c.rank < c.world_size, "--rank must be in [0, --world-size " +
                                                    std::to_string(c.world_size) + "), got " +
                                                    std::to_string(c.rank));
  require(c.world_size == 1 || !c.dist_store.empty(),
          "--world-size " + std::to_string(c.world_size) +
              " needs --dist-store file:PATH or tcp:HOST:PORT");
  require(std::isfinite(c.dist_timeout) && c.dist_timeout > 0, "--dist-timeout must be > 0 s");
}

}  // namespace

TrainingStage parse_training_stage(const std::string& name) {
  if (name == "pretrain") return TrainingStage::kPretrain;
  if (name == "i2v") return TrainingStage::kI2V;
  if (name == "v2v") return TrainingStage::kV2V;
  throw std::invalid_argument("--stage must be pretrain, i2v or v2v, got '" + name + "'");
}

std::string stage_name(TrainingStage stage) {
  switch (stage) {
    case TrainingStage::kPretrain:
      return "pretrain";
    case TrainingStage::kI2V:
      return "i2v";
    case TrainingStage::kV2V:
      return "v2v";
  }
  return "?";
}

void validate(const TrainConfig& c) {
  const TrainingStage stage = parse_training_stage(c.stage);
  require(!c.data.empty(), "--data names no folder");
  require(!c.out.empty(), "--out (the run directory) is required");
  require(c.steps >= 1, "--steps must be >= 1, got " + std::to_string(c.steps));
  require(c.batch >= 1, "--batch must be >= 1, got " + std::to_string(c.batch));
  require(stage == TrainingStage::kPretrain || c.no_video || c.clip >= 2,
          "--clip must be >= 2 frames for video training, got " + std::to_string(c.clip));
  require(c.crop_height >= 32 && c.crop_height % 32 == 0 && c.crop_width >= 32 &&
              c.crop_width % 32 == 0,
          "--crop must be HxW with positive multiples of 32, got " + std::to_string(c.crop_height) +
              "x" + std::to_string(c.crop_width));
  require(c.iters >= 1, "--iters must be >= 1, got " + std::to_string(c.iters));
  require(std::isfinite(c.lr) && c.lr > 0, "--lr must be finite and > 0");
  require(std::isfinite(c.weight_decay) && c.weight_decay >= 0, "weight decay must be >= 0");
  require(std::isfinite(c.fusion_lr_scale) && c.fusion_lr_scale > 0 && c.fusion_lr_scale <= 1000,
          "--fusion-lr-scale must be in (0, 1000], got " + std::to_string(c.fusion_lr_scale));
  require(c.warm_start == -1.0 || (c.warm_start >= 0 && c.warm_start <= 1),
          "--warm-start must be in [0, 1], got " + std::to_string(c.warm_start));
  require(c.temporal_filter == -1.0 || (c.temporal_filter >= 0 && c.temporal_filter <= 1),
          "--temporal-filter must be in [0, 1], got " + std::to_string(c.temporal_filter));
  require(c.temporal_filter_px == -1.0 ||
              (std::isfinite(c.temporal_filter_px) && c.temporal_filter_px > 0),
          "--temporal-filter-px must be > 0, got " + std::to_string(c.temporal_filter_px));
  require(c.momentum >= 0 && c.momentum <= 1,
          "--momentum must be in [0, 1], got " + std::to_string(c.momentum));
  require(std::isfinite(c.eps) && c.eps > 0, "--eps must be finite and > 0");
  require(std::isfinite(c.tau) && c.tau >= 0, "--tau must be finite and >= 0");
  require(c.threads >= 0, "--threads must be >= 0");
  require(c.checkpoint_every >= 1, "--checkpoint-every must be >= 1");
  require(c.log_every >= 1, "--log-every must be >= 1");
  require(c.engine == "graph" || c.engine == "sequential",
          "--engine must be graph or sequential, got '" + c.engine + "'");
  require(c.clips_in_flight >= 1,
          "--clips-in-flight must be >= 1, got " + std::to_string(c.clips_in_flight));
  require(c.stop_after >= 0 && c.stop_after <= c.steps,
          "--stop-after must be in [0, --steps], got " + std::to_string(c.stop_after));
  require(!c.keyframe_clips || c.clip >= 2,
          "--keyframe-clips needs --clip >= 2 frames, got " + std::to_string(c.clip));
  validate_ablations(c, stage);
  validate_data_parallel(c);
}

AugmentOptions augment_options(const TrainConfig& config) {
  AugmentOptions options;
  options.crop_height = config.crop_height;
  options.crop_width = config.crop_width;
  options.photometric_per_frame = config.frame_augment;
  options.full_frame_teacher = config.full_frame_teacher;
  if (!config.augment) {
    options.photometric = false;
    options.min_scale_log2 = 0.0;
    options.max_scale_log2 = 0.0;
    options.stretch_probability = 0.0;
    options.y_jitter = false;
  }
  return options;
}

void parse_crop(const std::string& text, TrainConfig& config) {
  static const std::regex pattern(R"((\d{1,5})x(\d{1,5}))");
  std::smatch match;
  if (!std::regex_match(text, match, pattern)) {
    throw std::invalid_argument("--crop must be HxW in pixels (e.g. 256x320), got '" + text + "'");
  }
  config.crop_height = std::stoi(match[1].str());
  config.crop_width = std::stoi(match[2].str());
}

void check_resumable(const std::string& saved_identity, const TrainConfig& config,
                     const std::string& checkpoint_path) {
  json saved;
  try {
    saved = json::parse(saved_identity);
  } catch (const json::exception&) {
    throw std::runtime_error("checkpoint '" + checkpoint_path + "': its configuration is not JSON");
  }
  const json current = json::parse(training_identity_json(config));
  const int saved_world = saved.value("world_size", 1);
  if (saved_world != config.world_size) {
    throw std::runtime_error("checkpoint '" + checkpoint_path + "': was written by " +
                             std::to_string(saved_world) + " data-parallel process(es), this run " +
                             "has --world-size " + std::to_string(config.world_size) +
                             "; resume with the same world size");
  }
  if (saved.value("float64", false) != config.float64) {
    throw std::runtime_error("checkpoint '" + checkpoint_path + "': was written " +
                             (config.float64 ? "without" : "with") +
                             " --float64; resume with the same precision");
  }
  for (const auto& [key, value] : current.items()) {
    const auto it = saved.find(key);
    if (it == saved.end() || *it != value) {
      throw std::runtime_error("checkpoint '" + checkpoint_path + "': was written with " + key +
                               " = " + (it == saved.end() ? "(absent)" : it->dump()) +
                               ", this run has " + value.dump() +
                               "; resume with the same settings");
    }
  }
}

}  // namespace tistsl::stages
