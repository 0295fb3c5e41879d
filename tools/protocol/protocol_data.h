// The data side of a paper protocol: the folds (who trains, who is tested), the test sequences of
// a fold with their ground truth written once as PFM files, and the evaluation of one method's
// predictions on them. Free of LibTorch.
//
// SCARED: one fold per held-out subject ("subject_N"); it trains on the other subjects'
// dataset_N folders and tests on the held-out subject's keyframe videos, first test_frames
// frames, ground truth from data/scene_points (ScaredOptions::video_ground_truth).
// Hamlyn: one fold "all" that trains on every SCARED subject of train_root and tests on the
// Hamlyn sequences of root (first test_frames frames) that the config does not exclude.
// Synthetic: one fold "seed_S" per training seed over the generated videos (synthetic_data.h).
// Not thread-safe (datasets decode statefully).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "stages/datasets/dataset.h"
#include "stages/eval/sequence_evaluator.h"
#include "tools/protocol/protocol_config.h"

namespace tistsl::tools {

struct ProtocolFold {
  std::string name;                      // "subject_3" | "all" | "seed_0"
  std::vector<std::string> train_roots;  // dataset_N folders (or videos) the fold trains on
  std::string test_root;                 // dataset_N folder (SCARED), the Hamlyn root, or the
                                         // folder of the held-out synthetic videos
  std::optional<uint64_t> seed;          // TrainConfig::seed of the stages trained per fold
};

// One test sequence of a fold, its frames' names and ground-truth files.
struct TestSequence {
  std::size_t index = 0;                   // in TestSet::dataset.sequences
  std::string name;                        // the dataset's sequence name
  std::string slug;                        // file-system name
  std::vector<std::string> frames;         // frame names (outputs are named after them)
  std::vector<std::string> ground_truths;  // PFM per frame (all 0 where unknown)
  std::vector<std::string> flows;          // .flo from frame i to i + 1 when the data give the
                                           // flow of every pair (synthetic), else empty
  stages::EvaluationOptions evaluation;    // with depth when calibrated and config.depth
};

struct TestSet {
  stages::Dataset dataset;
  std::vector<TestSequence> sequences;
};

// The dataset_N folders of a SCARED release by subject number (found up to three levels below
// root). Throws std::runtime_error("SCARED root 'ROOT': ...") when root is not a folder or a
// subject of `subjects` has no folder.
std::map<int, std::string> scared_subject_folders(const std::string& root,
                                                  const std::vector<int>& subjects);

// The folds the configuration runs (config.folds selects SCARED folds). Throws as above, or
// std::runtime_error naming the missing root option.
std::vector<ProtocolFold> plan_folds(const ProtocolConfig& config);

// Opens the fold's test sequences. Throws std::runtime_error naming the root when none is left.
TestSet open_test_set(const ProtocolConfig& config, const ProtocolFold& fold);

// Writes the ground truth of every test sequence under `folder`/SLUG/NAME.pfm (and the forward
// flow as SLUG/flow/NAME.flo when every frame but the last has one), reading every frame once,
// and fills in frames, ground_truths and flows.
void write_ground_truth(TestSet& set, const std::string& folder, std::ostream& log);

// A name safe as a folder: characters outside [A-Za-z0-9._-] become '_'.
std::string slug(const std::string& name);

// Evaluates the predictions `run_dir(sequence)`/disparity/NAME.pfm of every test sequence (TEPE
// along the ground-truth flow where there is one, else zero flow), and with `confidence` also
// the ST-CFM confidence RUN_DIR/confidence/NAME.png (AUROC of 1 - W against error > 1 px, mean W,
// share W < 0.5). Throws std::runtime_error naming the file when a file is missing or unreadable.
stages::EvaluationResult evaluate_runs(const ProtocolConfig& config, const TestSet& set,
                                       const std::vector<std::string>& run_dirs,
                                       bool confidence = false);

}  // namespace tistsl::tools
