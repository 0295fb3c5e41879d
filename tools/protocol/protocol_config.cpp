#include "tools/protocol/protocol_config.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "stages/datasets/scared.h"
#include "stages/eval/sequence_evaluator.h"
#include "stages/training/training_data.h"

namespace tistsl::tools {

namespace {

using nlohmann::json;

// Reads typed values out of one JSON object; every error names the file and the key path.
class Reader {
 public:
  Reader(const std::string& source, const json& object, std::string path)
      : source_(source), object_(object), path_(std::move(path)) {
    if (!object_.is_object()) fail("", "must be an object, got " + object_.dump());
  }

  [[noreturn]] void fail(const std::string& key, const std::string& rule) const {
    const std::string name = key.empty() ? path_ : (path_.empty() ? key : path_ + "." + key);
    throw std::runtime_error("config '" + source_ + "': key '" + name + "' " + rule);
  }

  // Throws for a key outside `allowed` (keys starting with '_' are comments).
  void only(const std::set<std::string>& allowed) const {
    for (const auto& item : object_.items()) {
      if (item.key().rfind('_', 0) == 0 || allowed.count(item.key())) continue;
      fail(item.key(), "is not a known key");
    }
  }

  bool has(const std::string& key) const { return object_.contains(key); }
  Reader object(const std::string& key) const {
    return Reader(source_, object_.at(key), path_.empty() ? key : path_ + "." + key);
  }
  const json& raw(const std::string& key) const { return object_.at(key); }

  void get(const std::string& key, std::string& out) const {
    if (!has(key)) return;
    if (!raw(key).is_string()) fail(key, "must be a string, got " + raw(key).dump());
    out = raw(key).get<std::string>();
  }
  void get(const std::string& key, bool& out) const {
    if (!has(key)) return;
    if (!raw(key).is_boolean()) fail(key, "must be true or false, got " + raw(key).dump());
    out = raw(key).get<bool>();
  }
  void get(const std::string& key, double& out) const {
    if (!has(key)) return;
    if (!raw(key).is_number() || !std::isfinite(raw(key).get<double>())) {
      fail(key, "must be a finite number, got " + raw(key).dump());
    }
    out = raw(key).get<double>();
  }
  template <typename Int>
  void get_int(const std::string& key, Int& out, int64_t min) const {
    if (!has(key)) return;
    const json& value = raw(key);
    if (!value.is_number_integer() || value.get<int64_t>() < min ||
        value.get<int64_t>() > std::numeric_limits<int>::max()) {
      fail(key, "must be an integer >= " + std::to_string(min) + ", got " + value.dump());
    }
    out = static_cast<Int>(value.get<int64_t>());
  }
  void get(const std::string& key, std::vector<std::string>& out) const {
    if (!has(key)) return;
    const json& value = raw(key);
    bool ok = value.is_array();
    for (const json& item : value) ok = ok && item.is_string();
    if (!ok) fail(key, "must be a list of strings, got " + value.dump());
    out = value.get<std::vector<std::string>>();
  }
  void get(const std::string& key, std::vector<int>& out) const {
    if (!has(key)) return;
    const json& value = raw(key);
    bool ok = value.is_array();
    for (const json& item : value) ok = ok && item.is_number_integer() && item.get<int>() >= 1;
    if (!ok) fail(key, "must be a list of integers >= 1, got " + value.dump());
    out = value.get<std::vector<int>>();
  }
  Reader element(const std::string& key, std::size_t i) const {
    return Reader(source_, raw(key).at(i),
                  (path_.empty() ? key : path_ + "." + key) + "[" + std::to_string(i) + "]");
  }
  std::size_t list_size(const std::string& key) const {
    if (!has(key)) return 0;
    if (!raw(key).is_array()) fail(key, "must be a list, got " + raw(key).dump());
    return raw(key).size();
  }

 private:
  const std::string& source_;
  const json& object_;
  std::string path_;
};

const std::set<std::string> kTrainKeys = {"batch",
                                          "clip",
                                          "crop",
                                          "iters",
                                          "lr",
                                          "weight_decay",
                                          "momentum",
                                          "eps",
                                          "tau",
                                          "no_video",
                                          "no_fvp",
                                          "no_stcfm",
                                          "augment",
                                          "seed",
                                          "threads",
                                          "device",
                                          "checkpoint_every",
                                          "log_every"};

void read_train_keys(const Reader& r, stages::TrainConfig& c) {
  r.get_int("batch", c.batch, 1);
  r.get_int("clip", c.clip, 1);
  if (r.has("crop")) {
    std::string crop;
    r.get("crop", crop);
    try {
      stages::parse_crop(crop, c);
    } catch (const std::invalid_argument& error) {
      r.fail("crop", std::string("is bad: ") + error.what());
    }
  }
  r.get_int("iters", c.iters, 1);
  r.get("lr", c.lr);
  r.get("weight_decay", c.weight_decay);
  r.get("momentum", c.momentum);
  r.get("eps", c.eps);
  r.get("tau", c.tau);
  r.get("no_video", c.no_video);
  r.get("no_fvp", c.no_fvp);
  r.get("no_stcfm", c.no_stcfm);
  r.get("augment", c.augment);
  int64_t seed = static_cast<int64_t>(c.seed);
  r.get_int("seed", seed, 0);
  c.seed = static_cast<uint64_t>(seed);
  r.get_int("threads", c.threads, 0);
  r.get("device", c.device);
  r.get_int("checkpoint_every", c.checkpoint_every, 1);
  r.get_int("log_every", c.log_every, 1);
}

ProtocolStage read_stage(const Reader& r, const stages::TrainConfig& common) {
  std::set<std::string> keys = kTrainKeys;
  keys.insert({"stage", "steps", "data", "dataset"});
  r.only(keys);
  ProtocolStage stage;
  stage.train = common;
  if (!r.has("stage")) r.fail("stage", "is required (pretrain | i2v | v2v)");
  r.get("stage", stage.train.stage);
  if (!is_stage_name(stage.train.stage)) {
    r.fail("stage", "must be pretrain, i2v or v2v, got '" + stage.train.stage + "'");
  }
  if (!r.has("steps")) r.fail("steps", "is required (optimizer steps of the stage)");
  r.get_int("steps", stage.train.steps, 1);
  r.get("data", stage.train.data);
  stage.train.dataset = "scared";
  r.get("dataset", stage.train.dataset);
  const std::vector<std::string> kinds = stages::training_data_kinds();
  if (std::find(kinds.begin(), kinds.end(), stage.train.dataset) == kinds.end()) {
    r.fail("dataset", "names no training data kind, got '" + stage.train.dataset + "'");
  }
  stage.shared = !stage.train.data.empty();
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

ProtocolTraining read_training(const Reader& r) {
  r.only({"init", "preset", "common", "stages"});
  ProtocolTraining training;
  r.get("init", training.init);
  r.get("preset", training.preset);
  stages::TrainConfig common;
  if (r.has("common")) {
    const Reader c = r.object("common");
    c.only(kTrainKeys);
    read_train_keys(c, common);
  }
  for (std::size_t i = 0; i < r.list_size("stages"); ++i) {
    training.stages.push_back(read_stage(r.element("stages", i), common));
    const bool after_fold_stage = i > 0 && !training.stages[i - 1].shared;
    if (training.stages.back().shared && after_fold_stage) {
      r.element("stages", i)
          .fail("data",
                "is given, but a stage trained per fold comes before it (stages with "
                "their own data are trained once, so they must come first)");
    }
  }
  return training;
}

ProtocolMethod read_method(const Reader& r) {
  r.only({"name", "matcher", "weights", "mode", "iters", "post", "transforms", "settings"});
  ProtocolMethod m;
  if (!r.has("name")) r.fail("name", "is required (the table row)");
  r.get("name", m.name);
  if (m.name.empty()) r.fail("name", "must not be empty");
  r.get("weights", m.weights);
  m.matcher = m.weights.empty() ? "sgbm" : "tis";
  r.get("matcher", m.matcher);
  r.get("mode", m.mode);
  if (m.mode != "ip" && m.mode != "fvp" && m.mode != "bidirectional") {
    r.fail("mode", "must be ip, fvp or bidirectional, got '" + m.mode + "'");
  }
  r.get_int("iters", m.iters, 1);
  r.get("post", m.post);
  r.get("transforms", m.transforms);
  r.get("settings", m.settings);
  for (const std::string& setting : m.settings) {
    if (setting.find('=') == std::string::npos || setting.front() == '=') {
      r.fail("settings", "entries must be KEY=VALUE, got '" + setting + "'");
    }
  }
  if (m.matcher == "tis" && m.weights.empty()) {
    r.fail("weights", "is required with matcher tis (a stage: pretrain | i2v | v2v, or a file)");
  }
  return m;
}

ProtocolInference read_inference(const Reader& r) {
  r.only({"iters", "precision", "device", "threads", "window", "eps", "tau"});
  ProtocolInference i;
  r.get_int("iters", i.iters, 1);
  r.get("precision", i.precision);
  if (i.precision != "fp32" && i.precision != "bf16") {
    r.fail("precision", "must be fp32 or bf16, got '" + i.precision + "'");
  }
  r.get("device", i.device);
  r.get_int("threads", i.threads, 0);
  r.get_int("window", i.window, 2);
  r.get("eps", i.eps);
  r.get("tau", i.tau);
  if (i.eps <= 0) r.fail("eps", "must be > 0");
  if (i.tau < 0) r.fail("tau", "must be >= 0");
  return i;
}

std::vector<GivenWeights> read_weights(const Reader& r, const json& object) {
  std::vector<GivenWeights> weights;
  for (const auto& fold : object.items()) {
    if (fold.key().rfind('_', 0) == 0) continue;
    const Reader stages = r.object(fold.key());
    stages.only({"pretrain", "i2v", "v2v"});
    for (const auto& stage : fold.value().items()) {
      GivenWeights w{fold.key(), stage.key(), ""};
      stages.get(stage.key(), w.path);
      weights.push_back(w);
    }
  }
  return weights;
}

void read_data_keys(const Reader& r, ProtocolConfig& c) {
  r.get("root", c.root);
  r.get("train_root", c.train_root);
  r.get("subjects", c.subjects);
  r.get("folds", c.folds);
  r.get_int("test_frames", c.test_frames, 1);
  r.get("exclude_sequences", c.exclude_sequences);
  if (r.has("exclude_sizes")) {
    const json& sizes = r.raw("exclude_sizes");
    bool ok = sizes.is_array();
    for (const json& size : sizes) {
      ok = ok && size.is_array() && size.size() == 2 && size[0].is_number_integer() &&
           size[1].is_number_integer();
    }
    if (!ok) r.fail("exclude_sizes", "must be a list of [height, width], got " + sizes.dump());
    c.exclude_sizes = sizes.get<std::vector<std::vector<int>>>();
  }
  r.get("hamlyn_baseline_mm", c.hamlyn_baseline_mm);
  if (c.hamlyn_baseline_mm < 0) r.fail("hamlyn_baseline_mm", "must be >= 0 (0 = from the file)");
  r.get("plugins", c.plugins);
  r.get("out", c.out);
}

}  // namespace

bool is_stage_name(const std::string& weights) {
  return weights == "pretrain" || weights == "i2v" || weights == "v2v";
}

ProtocolConfig parse_protocol_config(const std::string& text, const std::string& source) {
  json document;
  try {
    document = json::parse(text, nullptr, true, true);
  } catch (const json::parse_error& error) {
    throw std::runtime_error("config '" + source + "': not valid JSON: " + error.what());
  }
  const Reader r(source, document, "");
  r.only({"protocol", "root", "train_root", "subjects", "folds", "test_frames", "exclude_sequences",
          "exclude_sizes", "hamlyn_baseline_mm", "plugins", "training", "weights", "inference",
          "evaluation", "methods", "out"});
  ProtocolConfig c;
  c.source = source;
  c.subjects = stages::scared_paper_subjects();
  if (!r.has("protocol")) r.fail("protocol", "is required (scared | hamlyn)");
  r.get("protocol", c.protocol);
  if (c.protocol != "scared" && c.protocol != "hamlyn") {
    r.fail("protocol", "must be scared or hamlyn, got '" + c.protocol + "'");
  }
  c.test_frames = c.protocol == "scared" ? 60 : 500;
  read_data_keys(r, c);
  if (r.has("training")) c.training = read_training(r.object("training"));
  if (r.has("weights")) c.weights = read_weights(r.object("weights"), r.raw("weights"));
  if (r.has("inference")) c.inference = read_inference(r.object("inference"));
  if (r.has("evaluation")) {
    const Reader e = r.object("evaluation");
    e.only({"protocol", "depth"});
    e.get("protocol", c.eval_protocol);
    e.get("depth", c.depth);
  }
  for (std::size_t i = 0; i < r.list_size("methods"); ++i) {
    c.methods.push_back(read_method(r.element("methods", i)));
  }
  validate(c);
  return c;
}

ProtocolConfig read_protocol_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("config '" + path + "': cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_protocol_config(text.str(), path);
}

std::string given_weights(const ProtocolConfig& config, const std::string& fold,
                          const std::string& stage) {
  for (const GivenWeights& w : config.weights) {
    if (w.fold == fold && w.stage == stage) return w.path;
  }
  return "";
}

void validate(const ProtocolConfig& c) {
  const auto fail = [&c](const std::string& key, const std::string& rule) {
    throw std::runtime_error("config '" + c.source + "': key '" + key + "' " + rule);
  };
  try {
    stages::parse_eval_protocol(c.eval_protocol);
  } catch (const std::invalid_argument& error) {
    fail("evaluation.protocol", error.what());
  }
  if (c.methods.empty()) fail("methods", "must list at least one method");
  std::set<std::string> names, trained;
  for (const ProtocolStage& stage : c.training.stages) {
    if (!trained.insert(stage.train.stage).second) {
      fail("training.stages", "names stage '" + stage.train.stage + "' twice");
    }
  }
  for (std::size_t i = 0; i < c.methods.size(); ++i) {
    const ProtocolMethod& m = c.methods[i];
    const std::string key = "methods[" + std::to_string(i) + "]";
    if (!names.insert(m.name).second) fail(key + ".name", "repeats '" + m.name + "'");
    if (!is_stage_name(m.weights) || trained.count(m.weights)) continue;
    bool given = false;
    for (const GivenWeights& w : c.weights) given = given || w.stage == m.weights;
    if (!given) {
      fail(key + ".weights", "names stage '" + m.weights +
                                 "', which training.stages does not train and weights does "
                                 "not give");
    }
  }
  for (int subject : c.folds) {
    if (std::find(c.subjects.begin(), c.subjects.end(), subject) == c.subjects.end()) {
      fail("folds", "holds subject " + std::to_string(subject) + ", which is not in subjects");
    }
  }
  if (c.protocol == "scared" && c.subjects.size() < 2) {
    fail("subjects", "needs at least 2 subjects for leave-one-subject-out");
  }
}

}  // namespace tistsl::tools
