// `tistsl train`: supervised pretraining and the I2V / V2V teacher-student stages of TiS-TSL
// (paper Sec. III-B, III-C) on datasets or stereo video directories; checkpoints, --resume,
// a JSON-lines log, a plot of the curves and exported weights for predict / infer
// (stages/training/train_run.h lists the run directory's files).
#pragma once

#include <CLI/CLI.hpp>

#include "stages/training/train_config.h"

namespace tistsl::tools {

// Registers the subcommand on `app`; its callback runs run_train.
void add_train_command(CLI::App& app);

// Declares on `command` one flag per row of stages::train_fields() that has one, into `config`
// (train_fields.h). add_train_command adds --data, --crop and --nproc on top.
void add_train_field_flags(CLI::App* command, stages::TrainConfig& config);

// Sets the thread budget and runs the training. Throws std::exception with one line naming the
// option or input and the rule on any failure.
void run_train(const stages::TrainConfig& config);

}  // namespace tistsl::tools
