// The configuration of a paper protocol run (`tistsl protocol scared|hamlyn`): which data, how
// each fold trains (pretrain -> i2v -> v2v through stages::run_training), which methods are
// inferred and how they are evaluated. Read from a JSON file (configs/protocol_*.json); command
// line flags then override single values.
//
// JSON keys (every other key is an error; keys starting with '_' are comments):
//   protocol             "scared" | "hamlyn"
//   root, train_root     data folders (usually given by --root / --train-root)
//   subjects             SCARED subjects (dataset_N) of the cross-validation; default 1,2,3,6,7
//   folds                held-out subjects to run (SCARED); empty = all
//   test_frames          first N frames of every test video (paper: 60 SCARED, 500 Hamlyn)
//   exclude_sequences    Hamlyn sequence names left out of the test ("rectified05")
//   exclude_sizes        Hamlyn frame sizes [height, width] left out of the test
//   hamlyn_baseline_mm   Hamlyn stereo baseline, mm; 0 = from intrinsics.txt
//   plugins              stage plugins (.so) loaded before the methods are resolved
//   training             {init, preset, common: {TrainConfig keys}, stages: [{stage, steps,
//                        data, dataset, and any common key}]}; TrainConfig keys: batch, clip,
//                        crop ("HxW"), iters, lr, weight_decay, momentum, eps, tau, no_video,
//                        no_fvp, no_stcfm, augment, seed, threads, device, checkpoint_every,
//                        log_every
//   weights              {"<fold>": {"<stage>": "file.safetensors"}}: given weights, no training
//   inference            {iters, precision, device, threads, window, eps, tau}
//   evaluation           {protocol: codd | dynamicstereo, depth: bool}
//   methods              [{name, matcher, weights, mode, iters, post, transforms, settings}]
// Stateless functions, thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "stages/training/train_config.h"

namespace tistsl::tools {

// One training stage of the chain: the TrainConfig it runs with (stage, steps, batch, crop, ...:
// stages::TrainConfig defaults, then training.common, then the stage's own keys). The runner fills
// in out, init, resume and, when `train.data` is empty, the fold's training subjects.
struct ProtocolStage {
  stages::TrainConfig train;
  bool shared = false;  // `data` given: trained once for all folds (a prefix of the chain only)
};

struct ProtocolTraining {
  std::string init;    // initial weights of the first stage; empty = random
  std::string preset;  // architecture; empty = that of init, else "official"
  std::vector<ProtocolStage> stages;
};

// One row of the table.
struct ProtocolMethod {
  std::string name;                     // row label, unique
  std::string matcher = "tis";          // tis | sgbm | a plugin matcher
  std::string weights;                  // tis: a training stage name or a .safetensors file
  std::string mode = "fvp";             // ip | fvp | bidirectional
  int64_t iters = 0;                    // 0 = inference.iters
  std::vector<std::string> post;        // extra post-process stages
  std::vector<std::string> transforms;  // frame transform stages
  std::vector<std::string> settings;    // KEY=VALUE stage options
};

struct ProtocolInference {
  int64_t iters = 12;  // GRU iterations (paper: 12)
  std::string precision = "fp32";
  std::string device = "cpu";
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
  std::size_t test_frames = 0;
  std::vector<std::string> exclude_sequences;
  std::vector<std::vector<int>> exclude_sizes;  // [height, width]
  double hamlyn_baseline_mm = 0.0;
  std::vector<std::string> plugins;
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

// The given weights of `fold`'s `stage`, or empty.
std::string given_weights(const ProtocolConfig& config, const std::string& fold,
                          const std::string& stage);

// True when `weights` names a training stage (pretrain, i2v, v2v) rather than a file.
bool is_stage_name(const std::string& weights);

}  // namespace tistsl::tools
