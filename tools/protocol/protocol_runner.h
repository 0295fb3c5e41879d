// Runs a paper protocol end to end: for the synthetic protocol first its data
// (synthetic_data.h); then per fold the training stages (protocol_training.h: a graph of
// pretrain / i2v / v2v stages, each initialised from the weights of the stage its `from` names),
// the inference of every method on the fold's test sequences (tools/cli/infer_command.h, the real
// pipeline), the evaluation (stages/eval; bidirectional runs also score their ST-CFM confidence)
// and the outputs.
//
// Files under config.out:
//   data/SPLIT/seed_S/       synthetic: the generated videos
//   train/FOLD/STAGE/        run directories of the training stages (train/shared/STAGE for
//                            shared stages, trained once for all folds)
//   ground_truth/FOLD/SEQ/   the test ground truth as PFM (0 = unknown), and flow/ where known
//   runs/METHOD/FOLD/SEQ/    infer run directories (disparity/NAME.pfm, run.json); a method whose
//                            weights are the same in every fold runs once per test sequence the
//                            folds share (under the first fold)
//   eval/METHOD.json         the method's metrics: every fold's sequences pooled, per fold too
//   table.md, table.json     scared, hamlyn: the paper's Table I layout (paper_tables.h);
//                            synthetic: its Table III layout (synthetic_tables.h)
//   report.html              scared, hamlyn: tables, paired tests and pictures of each fold's
//                            first sequence
//   timings.json             the wall time of every data, training and inference step
// Continuing: a video directory, a training stage whose weights.safetensors exists (one with only
// a checkpoint resumes) and an inference run whose run.json exists are reused, so an interrupted
// protocol picks up where it stopped. Single-threaded apart from the pipeline and LibTorch.
#pragma once

#include <ostream>
#include <string>

#include "pipeline/stage_registry.h"
#include "tools/protocol/protocol_config.h"

namespace tistsl::tools {

struct ProtocolRun {
  bool dry_run = false;  // print the plan (data, folds, training stages, runs) and do nothing
  std::string command;   // the command line, shown in the report
};

// Throws std::runtime_error / std::invalid_argument with one line naming the input and the rule;
// outputs are written atomically.
void run_protocol(const ProtocolConfig& config, const ProtocolRun& run,
                  pipeline::StageRegistry& registry, std::ostream& log);

}  // namespace tistsl::tools
