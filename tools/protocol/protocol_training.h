// The training side of a protocol run: which stages of the config's graph a fold needs (those the
// methods use and the ones they start from, unless given weights stand in), and training or
// reusing them through run_train (tools/cli/train_command.h), each from the weights of the stage
// its `from` names.
//
// Run directories: OUT/train/FOLD/NAME, or OUT/train/shared/NAME for shared stages (trained once,
// then reused by every fold). A stage whose weights.safetensors exists is reused; one with only
// a checkpoint resumes. Single-threaded apart from LibTorch.
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "tools/protocol/protocol_config.h"
#include "tools/protocol/protocol_data.h"
#include "tools/protocol/protocol_timings.h"

namespace tistsl::tools {

// Stage name -> weights file.
using WeightsByStage = std::map<std::string, std::string>;

// needed[i]: training.stages[i] is trained (or given) for `fold`.
std::vector<bool> stages_needed(const ProtocolConfig& config, const std::string& fold);

// The weights of every stage the fold needs, and the given weights of stage kinds the config does
// not train. A dry run only prints the plan. Records each training's time under
// "train/FOLD/NAME" (or "train/shared/NAME"). Throws as run_train, or std::runtime_error when a
// training ends without weights.
WeightsByStage train_fold(const ProtocolConfig& config, const ProtocolFold& fold, bool dry_run,
                          ProtocolTimings& timings, std::ostream& log);

// Throws std::runtime_error naming the stage when a stage that one of `folds` needs has no data of
// its own, so it would train on the fold's data, but expects another kind (a sceneflow pretrain
// stage without --pretrain-data), or when training.init, which a needed stage starts from, is not a
// file.
void check_training_data(const ProtocolConfig& config, const std::vector<ProtocolFold>& folds);

}  // namespace tistsl::tools
