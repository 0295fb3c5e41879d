#include "stages/training/train_fields.h"

#include <nlohmann/json.hpp>

namespace tistsl::stages {

namespace {

using C = TrainConfig;
using Id = TrainField::Identity;

TrainField row(std::string key, TrainField::Member member, std::string help,
               Id identity = Id::kAlways) {
  TrainField field;
  field.key = std::move(key);
  field.member = member;
  field.help = std::move(help);
  field.identity = identity;
  return field;
}

TrainField at_least(TrainField field, int64_t min) {
  field.min = min;
  return field;
}

// Not a generic key of a protocol's training block: a setting of one run (--out, --resume,
// the data-parallel ones), or one that a protocol reads with its own rule (stage, steps, ...).
TrainField no_protocol_key(TrainField field) {
  field.protocol = false;
  return field;
}

TrainField required(TrainField field) {
  field.required = true;
  return field;
}

// Set through another flag or key (--crop, --data).
TrainField derived(TrainField field) {
  field.flag = false;
  field.protocol = false;
  return field;
}

TrainField negated(TrainField field) {
  field.negated = true;
  return field;
}

// What is trained from what: the stage, its data, its start and its architecture.
std::vector<TrainField> start_fields() {
  const Id never = Id::kNever;
  return {
      required(no_protocol_key(row("stage", &C::stage, "pretrain | i2v | v2v"))),
      derived(row("data", &C::data, "training folders")),
      no_protocol_key(row("dataset", &C::dataset, "kind of the folders")),
      required(no_protocol_key(row("out", &C::out, "run directory", never))),
      no_protocol_key(
          row("init", &C::init, "initial weights (safetensors) of student and teacher")),
      no_protocol_key(row("preset", &C::preset,
                          "architecture (official|small); default: that of --init, else "
                          "official")),
  };
}

// How it is trained: the schedule, the losses, the ablations and the options of the pilots.
std::vector<TrainField> method_fields() {
  const Id changed = Id::kWhenChanged;
  return {
      row("warm_start", &C::warm_start,
          "FVP/BVP: share of the neighbour's final disparity in each frame's starting "
          "disparity, 0..1 (not in the paper; default: that of --init, else 0)",
          changed),
      no_protocol_key(row("steps", &C::steps, "optimizer steps")),
      at_least(row("batch", &C::batch, "labelled pairs and clips per step"), 1),
      at_least(row("clip", &C::clip, "frames per clip"), 1),
      derived(row("crop_height", &C::crop_height, "training crop height, px")),
      derived(row("crop_width", &C::crop_width, "training crop width, px")),
      at_least(row("iters", &C::iters, "GRU iterations in training"), 1),
      row("lr", &C::lr, "one-cycle peak learning rate"),
      row("weight_decay", &C::weight_decay, "AdamW weight decay"),
      row("momentum", &C::momentum, "teacher EMA momentum"),
      row("fusion_lr_scale", &C::fusion_lr_scale,
          "learning rate of the temporal fusion, times --lr (it starts at identity)", changed),
      row("eps", &C::eps, "ST-CFM sharpness, 1/px (Table IV)"),
      row("tau", &C::tau, "ST-CFM threshold, px (Table IV)"),
      row("no_video", &C::no_video,
          "ablation (i2v): no clip term, labelled images only (Table III row 1)"),
      row("no_fvp", &C::no_fvp,
          "ablation: the student's clip term in IP mode instead of FVP (row 2)"),
      row("no_stcfm", &C::no_stcfm, "ablation (v2v): ST-CFM weight W = 1 (row 4)"),
      negated(row("augment", &C::augment, "no IGEV augmentation: a plain random crop only")),
      row("frame_augment", &C::frame_augment,
          "clips: the student's colour jitter and eraser drawn per frame, not per clip", changed),
      row("keyframe_clips", &C::keyframe_clips,
          "also train the student's clip mode on clips ending at a labelled frame, against its "
          "ground truth (not in the paper)",
          changed),
      row("full_frame_teacher", &C::full_frame_teacher,
          "the teacher predicts whole frames and its pseudo labels are cut to the student's "
          "crop (not in the paper)",
          changed),
      row("update_bn_statistics", &C::update_bn_statistics,
          "i2v/v2v: let BatchNorm3d's running statistics follow the student's batches, as "
          "IGEV's training does (default: held at those of --init)",
          changed),
      row("temporal_filter", &C::temporal_filter,
          "FVP/BVP: weight of the neighbour's filtered output in each frame's output where the "
          "two agree, 0..1 (not in the paper; default: that of --init, else 0)",
          changed),
      row("temporal_filter_px", &C::temporal_filter_px,
          "FVP/BVP: the difference, px, at which the temporal filter's weight falls to "
          "exp(-1/2) of --temporal-filter (default: that of --init, else 1)",
          changed),
      row("seed", &C::seed, "data order, augmentation and initialisation seed"),
  };
}

// How the run is carried out: threads, device, checkpoints, the step loop, data parallelism.
std::vector<TrainField> run_fields() {
  const Id changed = Id::kWhenChanged, never = Id::kNever;
  return {
      row("threads", &C::threads, "LibTorch threads (0 = all cores)", never),
      row("device", &C::device, "cpu | cuda | cuda:N", never),
      no_protocol_key(
          row("resume", &C::resume, "continue the run in --out from its checkpoint", never)),
      at_least(row("checkpoint_every", &C::checkpoint_every, "steps between checkpoints", never),
               1),
      no_protocol_key(row("stop_after", &C::stop_after,
                          "stop after this many steps of the schedule (0 = --steps); resume later",
                          never)),
      at_least(row("log_every", &C::log_every, "steps between progress lines", never), 1),
      no_protocol_key(row("engine", &C::engine,
                          "v2v step loop: graph (teacher FVP and BVP in parallel) | sequential",
                          never)),
      no_protocol_key(row("clips_in_flight", &C::clips_in_flight,
                          "graph engine: clips drawn ahead of the step that finishes", never)),
      no_protocol_key(
          row("world_size", &C::world_size, "data-parallel processes training together", changed)),
      no_protocol_key(
          row("rank", &C::rank, "this process, 0..world-size-1 (rank 0 writes the files)", never)),
      no_protocol_key(row("dist_store", &C::dist_store,
                          "where the ranks meet: file:PATH or tcp:HOST:PORT (rank 0 serves it)",
                          never)),
      no_protocol_key(
          row("dist_timeout", &C::dist_timeout, "s to wait for the ranks, per collective", never)),
      no_protocol_key(
          row("float64", &C::float64,
              "train in float64 (slow): to check the arithmetic, e.g. that --nproc 2 trains "
              "as one process with the combined batch",
              changed)),
  };
}

}  // namespace

const std::vector<TrainField>& train_fields() {
  static const std::vector<TrainField> fields = [] {
    std::vector<TrainField> all = start_fields();
    for (auto* group : {&method_fields, &run_fields}) {
      std::vector<TrainField> more = (*group)();
      all.insert(all.end(), more.begin(), more.end());
    }
    return all;
  }();
  return fields;
}

std::string training_identity_json(const TrainConfig& config) {
  static const TrainConfig defaults;
  nlohmann::json identity = nlohmann::json::object();
  for (const TrainField& field : train_fields()) {
    if (field.identity == Id::kNever) continue;
    std::visit(
        [&](auto member) {
          if (field.identity == Id::kWhenChanged && config.*member == defaults.*member) return;
          identity[field.key] = config.*member;
        },
        field.member);
  }
  return identity.dump();
}

std::string flag_name(const TrainField& field) {
  std::string name = field.key;
  for (char& c : name) {
    if (c == '_') c = '-';
  }
  return (field.negated ? "--no-" : "--") + name;
}

}  // namespace tistsl::stages
