// Runs a paper protocol end to end: per fold, the training chain (pretrain -> i2v -> v2v through
// stages::run_training, each stage initialised from the previous one's weights.safetensors), the
// inference of every method on the fold's test sequences (tools/cli/infer_command.h, the real
// pipeline), the evaluation (stages/eval) and the outputs.
//
// Files under config.out:
//   train/FOLD/STAGE/        run directories of the training stages (train/shared/STAGE for
//                            stages with their own data, trained once for all folds)
//   ground_truth/FOLD/SEQ/   the test ground truth as PFM (0 = unknown)
//   runs/METHOD/FOLD/SEQ/    infer run directories (disparity/NAME.pfm, run.json)
//   eval/METHOD.json         the method's metrics: every fold's sequences pooled, per fold too
//   table.md, table.json     the paper's Table I layout (tools/protocol/paper_tables.h)
//   report.html              tables, paired tests and pictures of each fold's first sequence
// Continuing: a training stage whose weights.safetensors exists is reused (one with only a
// checkpoint resumes), an inference run whose run.json exists is reused, so an interrupted
// protocol picks up where it stopped. Single-threaded apart from the pipeline and LibTorch.
#pragma once

#include <ostream>
#include <string>

#include "pipeline/stage_registry.h"
#include "tools/protocol/protocol_config.h"

namespace tistsl::tools {

struct ProtocolRun {
  bool dry_run = false;  // print the plan (folds, training stages, runs) and do nothing
  std::string command;   // the command line, shown in the report
};

// Throws std::runtime_error / std::invalid_argument with one line naming the input and the rule;
// outputs are written atomically.
void run_protocol(const ProtocolConfig& config, const ProtocolRun& run,
                  pipeline::StageRegistry& registry, std::ostream& log);

}  // namespace tistsl::tools
