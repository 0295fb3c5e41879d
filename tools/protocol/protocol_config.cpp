#include "tools/protocol/protocol_config.h"

#include <algorithm>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "stages/datasets/scared.h"
#include "stages/eval/sequence_evaluator.h"
#include "stages/matchers/inference_mode.h"
#include "tools/protocol/config_reader.h"
#include "tools/protocol/synthetic_config.h"
#include "tools/protocol/training_config.h"

namespace tistsl::tools {

namespace {

using nlohmann::json;
using Reader = ConfigReader;

// The entry's modes: `mode` (default fvp) or the list `modes`.
std::vector<stages::InferenceMode> read_modes(const Reader& r) {
  std::vector<std::string> modes = {"fvp"};
  if (r.has("mode") && r.has("modes")) r.fail("modes", "and 'mode' exclude each other");
  if (r.has("mode")) r.get("mode", modes.front());
  r.get("modes", modes);
  if (modes.empty()) r.fail("modes", "must list at least one mode");
  const std::string key = r.has("modes") ? "modes" : "mode";
  for (std::size_t i = 0; i < modes.size(); ++i) {
    if (!stages::find_inference_mode(modes[i])) {
      r.fail(key, stages::inference_mode_rule() + ", got '" + modes[i] + "'");
    }
    if (std::find(modes.begin(), modes.begin() + i, modes[i]) != modes.begin() + i) {
      r.fail(key, "repeats '" + modes[i] + "'");
    }
  }
  std::vector<stages::InferenceMode> typed;
  for (const std::string& mode : modes) typed.push_back(*stages::find_inference_mode(mode));
  return typed;
}

std::vector<ProtocolMethod> read_method(const Reader& r) {
  r.only(
      {"name", "matcher", "weights", "mode", "modes", "iters", "post", "transforms", "settings"});
  ProtocolMethod m;
  if (!r.has("name")) r.fail("name", "is required (the table row)");
  r.get("name", m.name);
  if (m.name.empty()) r.fail("name", "must not be empty");
  m.row = m.name;
  r.get("weights", m.weights);
  m.matcher = m.weights.empty() ? stages::sgbm_matcher() : stages::network_matcher();
  r.get_parsed("matcher", m.matcher, stages::parse_matcher_choice);
  if (m.matcher.kind == stages::MatcherKind::kAuto) {
    // Not the command line's auto, which would fall back to the embedded checkpoint.
    r.fail("matcher",
           "must be tis, sgbm or a plugin matcher's name (without it: tis with "
           "'weights', else sgbm), got 'auto'");
  }
  const std::vector<stages::InferenceMode> modes = read_modes(r);
  r.get_int("iters", m.iters, 1);
  r.get("post", m.post);
  r.get("transforms", m.transforms);
  r.get("settings", m.settings);
  for (const std::string& setting : m.settings) {
    if (setting.find('=') == std::string::npos || setting.front() == '=') {
      r.fail("settings", "entries must be KEY=VALUE, got '" + setting + "'");
    }
  }
  if (m.matcher.network() && m.weights.empty()) {
    r.fail("weights", "is required with matcher tis (a training stage's name, or a file)");
  }
  std::vector<ProtocolMethod> methods;
  for (const stages::InferenceMode mode : modes) {
    methods.push_back(m);
    methods.back().mode = mode;
    if (r.has("modes")) methods.back().name = m.row + " " + stages::inference_mode_name(mode);
  }
  return methods;
}

ProtocolInference read_inference(const Reader& r) {
  r.only({"iters", "precision", "device", "threads", "window", "eps", "tau"});
  ProtocolInference i;
  r.get_int("iters", i.iters, 1);
  std::string precision = stages::precision_name(i.precision);
  r.get("precision", precision);
  if (precision != "fp32" && precision != "bf16") {
    r.fail("precision", "must be fp32 or bf16, got '" + precision + "'");
  }
  i.precision = *stages::parse_precision_choice(precision);
  r.get_parsed("device", i.device, stages::parse_device_choice);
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

const ProtocolStage* find_stage(const ProtocolConfig& config, const std::string& name) {
  for (const ProtocolStage& stage : config.training.stages) {
    if (stage.name == name) return &stage;
  }
  return nullptr;
}

bool names_stage(const ProtocolConfig& config, const std::string& weights) {
  return is_stage_name(weights) || find_stage(config, weights) != nullptr;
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
          "exclude_sizes", "hamlyn_baseline_mm", "plugins", "synthetic", "training", "weights",
          "inference", "evaluation", "methods", "out"});
  ProtocolConfig c;
  c.source = source;
  c.subjects = stages::scared_paper_subjects();
  if (!r.has("protocol")) r.fail("protocol", "is required (scared | hamlyn | synthetic)");
  r.get("protocol", c.protocol);
  if (c.protocol != "scared" && c.protocol != "hamlyn" && c.protocol != "synthetic") {
    r.fail("protocol", "must be scared, hamlyn or synthetic, got '" + c.protocol + "'");
  }
  // Synthetic test videos are as long as the config makes them: 0 = every frame.
  c.test_frames = c.protocol == "scared" ? 60 : c.protocol == "hamlyn" ? 500 : 0;
  read_data_keys(r, c);
  if (c.protocol == "synthetic" && !r.has("synthetic")) {
    r.fail("synthetic", "is required by protocol synthetic (the videos to generate)");
  }
  if (r.has("synthetic")) {
    if (c.protocol != "synthetic") r.fail("synthetic", "is only used by protocol synthetic");
    c.synthetic = read_synthetic(r.object("synthetic"));
  }
  if (r.has("training")) c.training = read_training(r.object("training"), c.protocol);
  if (r.has("weights")) c.weights = read_weights(r.object("weights"), r.raw("weights"));
  if (r.has("inference")) c.inference = read_inference(r.object("inference"));
  if (r.has("evaluation")) {
    const Reader e = r.object("evaluation");
    e.only({"protocol", "depth"});
    e.get("protocol", c.eval_protocol);
    e.get("depth", c.depth);
  }
  for (std::size_t i = 0; i < r.list_size("methods"); ++i) {
    for (ProtocolMethod& m : read_method(r.element("methods", i))) {
      m.entry = i;
      c.methods.push_back(std::move(m));
    }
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
  std::string for_all;
  for (const GivenWeights& w : config.weights) {
    if (w.fold == fold && w.stage == stage) return w.path;
    if (w.fold == "all" && w.stage == stage) for_all = w.path;
  }
  return for_all;
}

namespace {

using Fail = std::function<void(const std::string&, const std::string&)>;

void validate_stages(const ProtocolConfig& c, const Fail& fail) {
  std::set<std::string> names;
  for (const ProtocolStage& stage : c.training.stages) {
    if (!names.insert(stage.name).second) {
      fail("training.stages", "names stage '" + stage.name + "' twice");
    }
  }
  for (const GivenWeights& w : c.weights) {
    if (!names_stage(c, w.stage)) {
      fail("weights." + w.fold + "." + w.stage,
           "is not a known key (pretrain, i2v, v2v or a training stage's name)");
    }
  }
  std::set<uint64_t> seeds;
  for (uint64_t seed : c.training.seeds) {
    if (!seeds.insert(seed).second) {
      fail("training.seeds", "repeats seed " + std::to_string(seed));
    }
  }
  if (c.protocol != "synthetic" && !c.training.seeds.empty()) {
    fail("training.seeds", "is only used by protocol synthetic (its folds are training seeds)");
  }
  if (c.protocol == "synthetic" && c.training.seeds.empty()) {
    fail("training.seeds", "must list at least one training seed (one fold each)");
  }
}

void validate_methods(const ProtocolConfig& c, const Fail& fail) {
  std::set<std::string> names;
  for (const ProtocolMethod& m : c.methods) {
    const std::string key = "methods[" + std::to_string(m.entry) + "]";
    if (!names.insert(m.name).second) fail(key + ".name", "repeats '" + m.name + "'");
    if (!m.matcher.network() || find_stage(c, m.weights)) continue;
    if (!is_stage_name(m.weights)) {
      const std::string suffix = ".safetensors";
      const bool file =
          m.weights.size() > suffix.size() &&
          m.weights.compare(m.weights.size() - suffix.size(), suffix.size(), suffix) == 0;
      if (!file) {
        fail(key + ".weights",
             "names no training stage ('" + m.weights + "') and is not a .safetensors file");
      }
      continue;
    }
    bool given = false;
    for (const GivenWeights& w : c.weights) given = given || w.stage == m.weights;
    if (!given) {
      fail(key + ".weights", "names stage '" + m.weights +
                                 "', which training.stages does not train and weights does "
                                 "not give");
    }
  }
}

}  // namespace

void validate(const ProtocolConfig& c) {
  const Fail fail = [&c](const std::string& key, const std::string& rule) {
    throw std::runtime_error("config '" + c.source + "': key '" + key + "' " + rule);
  };
  try {
    stages::parse_eval_protocol(c.eval_protocol);
  } catch (const std::invalid_argument& error) {
    fail("evaluation.protocol", error.what());
  }
  if (c.methods.empty()) fail("methods", "must list at least one method");
  validate_stages(c, fail);
  validate_methods(c, fail);
  for (int subject : c.folds) {
    if (std::find(c.subjects.begin(), c.subjects.end(), subject) == c.subjects.end()) {
      fail("folds", "holds subject " + std::to_string(subject) + ", which is not in subjects");
    }
  }
  if (c.protocol == "scared" && c.subjects.size() < 2) {
    fail("subjects", "needs at least 2 subjects for leave-one-subject-out");
  }
  if (c.protocol == "synthetic") validate_synthetic(c);
}

}  // namespace tistsl::tools
