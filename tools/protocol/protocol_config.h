// The configuration of a paper protocol run (`tistsl protocol scared|hamlyn|synthetic`): which
// data, how each fold trains (a graph of pretrain / i2v / v2v stages run through
// stages::run_training), which methods are inferred and how they are evaluated. Read from a JSON
// file (configs/protocol_*.json); command line flags then override single values.
//
// JSON keys (every other key is an error; keys starting with '_' are comments):
//   protocol             "scared" | "hamlyn" | "synthetic"
//   root, train_root     data folders (usually given by --root / --train-root)
//   subjects             SCARED subjects (dataset_N) of the cross-validation; default 1,2,3,6,7
//   folds                held-out subjects to run (SCARED); empty = all
//   test_frames          first N frames of every test video (paper: 60 SCARED, 500 Hamlyn;
//                        synthetic: every frame)
//   exclude_sequences    Hamlyn sequence names left out of the test ("rectified05")
//   exclude_sizes        Hamlyn frame sizes [height, width] left out of the test
//   hamlyn_baseline_mm   Hamlyn stereo baseline, mm; 0 = from intrinsics.txt
//   plugins              stage plugins (.so) loaded before the methods are resolved
//   synthetic            the generated data of protocol synthetic (synthetic_config.h)
//   training             {init, preset, seeds, common: {TrainConfig keys}, stages: [{name,
//                        from, stage, steps, data, dataset, model, and any common key}]};
//                        TrainConfig keys: "crop" ("HxW") and each row of
//                        stages::train_fields() with protocol = true (train_fields.h: batch,
//                        clip, iters, lr, momentum, ...). `model`: "weights" (default: the
//                        run's weights.safetensors, the teacher of I2V/V2V) or "student"
//                        (student.safetensors), what methods and later stages use. `seeds`
//                        (synthetic only): one fold per training seed, each setting
//                        TrainConfig::seed of the stages trained per fold
//   weights              {"<fold>" | "all": {"<stage name>": "file.safetensors"}}: given
//                        weights, no training ("all": every fold)
//   inference            {iters, precision, device, threads, window, eps, tau}
//   evaluation           {protocol: codd | dynamicstereo, depth: bool}
//   methods              [{name, matcher, weights, mode | modes, iters, post, transforms,
//                        settings}]; `modes` lists several modes: one method "NAME MODE" each
// Stateless functions, thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "stages/matchers/inference_mode.h"
#include "stages/matchers/matcher_choice.h"
#include "stages/network/device_choice.h"
#include "stages/network/precision_choice.h"
#include "stages/training/train_config.h"

namespace tistsl::tools {

// One training stage: the TrainConfig it runs with (stage, steps, batch, crop, ...:
// stages::TrainConfig defaults, then training.common, then the stage's own keys). The stages form
// a graph: each starts from the weights of the stage `from` names, which comes before it in the
// list (a chain when every `from` is left out). The runner fills in out, init, resume, the seed
// of a seed fold and, when `train.data` is empty, the fold's training data.
struct ProtocolStage {
  std::string name;  // unique, the folder and what methods and `from` name; default: train.stage
  std::string from;  // a stage listed before, or "init" (training.init); default: the one before
  stages::TrainConfig train;
  bool shared = false;  // trained once for all folds: `data` given (or, synthetic, a pretrain
                        // stage, which trains on the source videos); `from` must be shared too
  // The model the stage hands on: its student instead of weights.safetensors (the teacher where
  // there is one). With a slow teacher (momentum 0.999) the teacher of a short stage hardly
  // leaves its start (data/weights/README.md, "Seventh pilot").
  bool student_model = false;
};

struct ProtocolTraining {
  std::string init;             // weights that "from": "init" starts from; empty = random
  std::string preset;           // architecture; empty = that of init, else "official"
  std::vector<uint64_t> seeds;  // synthetic: the training seeds, one fold "seed_S" each
  std::vector<ProtocolStage> stages;
};

// One generated video kind of protocol synthetic (synthetic_config.h).
struct SyntheticSplit {
  std::string domain;           // stages::apply_synth_domain preset: source | target
  int frames = 24;              // frames per video
  std::vector<uint64_t> seeds;  // one video per seed
};

struct ProtocolSynthetic {
  int width = 320;                         // px, every video
  int height = 256;                        // px
  SyntheticSplit source{"source", 8, {}};  // fully labelled, for pretraining
  SyntheticSplit train{"target", 24, {}};  // frame 0 labelled only (label_first), I2V / V2V
  SyntheticSplit test{"target", 24, {}};   // fully labelled, held out
};

// One method of the table (a row in one mode).
struct ProtocolMethod {
  std::string name;       // unique; "ROW MODE" when the entry lists `modes`
  std::string row;        // the entry's own name (shared by its modes)
  std::size_t entry = 0;  // its entry in the config's methods list, for errors
  stages::MatcherChoice matcher = stages::network_matcher();  // default: sgbm without weights
  std::string weights;  // tis: a training stage name or a .safetensors file
  stages::InferenceMode mode = stages::InferenceMode::kForward;
  int64_t iters = 0;                    // 0 = inference.iters
  std::vector<std::string> post;        // extra post-process stages
  std::vector<std::string> transforms;  // frame transform stages
  std::vector<std::string> settings;    // KEY=VALUE stage options
};

struct ProtocolInference {
  int64_t iters = 12;                                         // GRU iterations (paper: 12)
  stages::Precision precision = stages::Precision::kFloat32;  // not auto: tables compare machines
  stages::DeviceChoice device;
  int threads = 0;         // 0 = every core
  std::size_t window = 4;  // bidirectional frames per window (paper: 4)
  double eps = 10.0;       // ST-CFM sharpness, 1/px (paper: 10)
  double tau = 1.0;        // ST-CFM threshold, px (paper: 1)
};

struct GivenWeights {
  std::string fold;   // "subject_3" (SCARED) or "all" (Hamlyn)
  std::string stage;  // pretrain | i2v | v2v
  std::string path;
};

struct ProtocolConfig {
  std::string source;  // the file it was read from, for errors
  std::string protocol;
  std::string root, train_root;
  std::vector<int> subjects;
  std::vector<int> folds;
  std::size_t test_frames = 0;  // 0 = every frame
  std::vector<std::string> exclude_sequences;
  std::vector<std::vector<int>> exclude_sizes;  // [height, width]
  double hamlyn_baseline_mm = 0.0;
  std::vector<std::string> plugins;
  ProtocolSynthetic synthetic;
  ProtocolTraining training;
  std::vector<GivenWeights> weights;
  ProtocolInference inference;
  std::string eval_protocol = "codd";
  bool depth = true;  // depth MAE where the sequence's calibration gives f and B
  std::vector<ProtocolMethod> methods;
  std::string out;
};

// Reads and validates a config file. Throws std::runtime_error("config 'PATH': ...") with one
// line naming the key and the rule (unknown key, wrong type, bad value, duplicate method name,
// a method that names a stage the training chain lacks, ...).
ProtocolConfig read_protocol_config(const std::string& path);

// The same from JSON text; `source` names it in errors.
ProtocolConfig parse_protocol_config(const std::string& text, const std::string& source);

// Checks the whole configuration after command line overrides; throws as above.
void validate(const ProtocolConfig& config);

// The given weights of `fold`'s `stage` (the fold's own, else those of "all"), or empty.
std::string given_weights(const ProtocolConfig& config, const std::string& fold,
                          const std::string& stage);

// True when `weights` names a training stage kind (pretrain, i2v, v2v).
bool is_stage_name(const std::string& weights);

// True when a method's `weights` names a stage (one of training.stages, or a stage kind that
// given weights stand in for) rather than a file.
bool names_stage(const ProtocolConfig& config, const std::string& weights);

// The training stage called `name`, or nullptr.
const ProtocolStage* find_stage(const ProtocolConfig& config, const std::string& name);

}  // namespace tistsl::tools
