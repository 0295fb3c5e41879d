#include "tools/protocol/training_config.h"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <type_traits>
#include <variant>
#include <vector>

#include "stages/training/train_fields.h"
#include "stages/training/training_data.h"

namespace tistsl::tools {

namespace {

using Reader = ConfigReader;

// The generic keys (rows of stages::train_fields() with protocol = true) and "crop".
std::set<std::string> train_keys() {
  std::set<std::string> keys = {"crop"};
  for (const stages::TrainField& field : stages::train_fields()) {
    if (field.protocol) keys.insert(field.key);
  }
  return keys;
}

// The stage's kind, steps, data and model keys; TrainConfig's own keys follow in read_stage.
void read_stage_identity(const Reader& r, const std::string& default_dataset,
                         ProtocolStage& stage) {
  if (!r.has("stage")) r.fail("stage", "is required (pretrain | i2v | v2v)");
  r.get("stage", stage.train.stage);
  if (!is_stage_name(stage.train.stage)) {
    r.fail("stage", "must be pretrain, i2v or v2v, got '" + stage.train.stage + "'");
  }
  stage.name = stage.train.stage;
  r.get("name", stage.name);
  if (stage.name.empty() || stage.name == "init") {
    r.fail("name", "must be a non-empty name other than 'init', got '" + stage.name + "'");
  }
  r.get("from", stage.from);
  if (r.has("from") && stage.from.empty()) r.fail("from", "must name a stage or 'init'");
  if (!r.has("steps")) r.fail("steps", "is required (optimizer steps of the stage)");
  r.get_int("steps", stage.train.steps, 1);
  r.get("data", stage.train.data);
  stage.train.dataset = default_dataset;
  r.get("dataset", stage.train.dataset);
  std::string model = "weights";
  r.get("model", model);
  if (model != "weights" && model != "student") {
    r.fail("model", "must be weights or student, got '" + model + "'");
  }
  stage.student_model = model == "student";
  const std::vector<std::string> kinds = stages::training_data_kinds();
  if (std::find(kinds.begin(), kinds.end(), stage.train.dataset) == kinds.end()) {
    r.fail("dataset", "names no training data kind, got '" + stage.train.dataset + "'");
  }
}

ProtocolStage read_stage(const Reader& r, const stages::TrainConfig& common,
                         const std::string& protocol) {
  std::set<std::string> keys = train_keys();
  keys.insert({"name", "from", "stage", "steps", "data", "dataset", "model"});
  r.only(keys);
  ProtocolStage stage;
  stage.train = common;
  // Synthetic training data are stereo video directories; SCARED's are its subjects.
  read_stage_identity(r, protocol == "synthetic" ? "directory" : "scared", stage);
  stage.shared =
      !stage.train.data.empty() || (protocol == "synthetic" && stage.train.stage == "pretrain");
  read_train_keys(r, stage.train);
  // The rest of TrainConfig's rules, with placeholders for what the runner fills in.
  stages::TrainConfig check = stage.train;
  check.out = "out";
  if (check.data.empty()) check.data = {"data"};
  try {
    stages::validate(check);
  } catch (const std::invalid_argument& error) {
    r.fail("", std::string("is not a valid training stage: ") + error.what());
  }
  return stage;
}

// `from` names a stage before this one (so the list is an order to train in), and a stage
// trained once for all folds cannot start from one trained per fold.
void link_stage(const Reader& r, const std::vector<ProtocolStage>& before, ProtocolStage& stage) {
  if (!r.has("from")) stage.from = before.empty() ? "init" : before.back().name;
  if (stage.from == "init") return;
  const auto parent = std::find_if(before.begin(), before.end(),
                                   [&](const ProtocolStage& s) { return s.name == stage.from; });
  if (parent == before.end()) {
    std::string names;
    for (const ProtocolStage& s : before) names += "'" + s.name + "', ";
    r.fail("from", "names no stage listed before it ('" + stage.from + "'; it may name " +
                       (names.empty() ? "only " : names + "or ") + "'init')");
  }
  if (stage.shared && !parent->shared) {
    r.fail(r.has("data") ? "data" : "from",
           "makes the stage trained once for all folds, but it starts from '" + parent->name +
               "', which is trained per fold (such stages must start from shared ones or init)");
  }
}

}  // namespace

void read_train_keys(const Reader& r, stages::TrainConfig& c) {
  for (const stages::TrainField& field : stages::train_fields()) {
    if (!field.protocol) continue;
    std::visit(
        [&](auto member) {
          auto& value = c.*member;
          using T = std::decay_t<decltype(value)>;
          if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
            r.get_int(field.key, value, field.min);
          } else {
            r.get(field.key, value);
          }
        },
        field.member);
  }
  if (r.has("crop")) {
    std::string crop;
    r.get("crop", crop);
    try {
      stages::parse_crop(crop, c);
    } catch (const std::invalid_argument& error) {
      r.fail("crop", std::string("is bad: ") + error.what());
    }
  }
}

ProtocolTraining read_training(const Reader& r, const std::string& protocol) {
  r.only({"init", "preset", "seeds", "common", "stages"});
  ProtocolTraining training;
  r.get("init", training.init);
  r.get("preset", training.preset);
  r.get_seeds("seeds", training.seeds);
  stages::TrainConfig common;
  if (r.has("common")) {
    const Reader c = r.object("common");
    c.only(train_keys());
    read_train_keys(c, common);
  }
  for (std::size_t i = 0; i < r.list_size("stages"); ++i) {
    const Reader element = r.element("stages", i);
    ProtocolStage stage = read_stage(element, common, protocol);
    link_stage(element, training.stages, stage);
    training.stages.push_back(std::move(stage));
  }
  return training;
}

}  // namespace tistsl::tools
