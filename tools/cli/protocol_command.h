// `tistsl protocol scared|hamlyn|synthetic --config FILE [--root DIR] --out DIR`: the paper's
// evaluation protocols (Sec. IV-A, Table I): SCARED leave-one-subject-out cross-validation and
// generalisation to Hamlyn, and its ablation (Table III) on generated source- and target-domain
// video; training, inference and evaluation driven by one config file (configs/protocol_*.json,
// tools/protocol/protocol_config.h); flags override its values.
#pragma once

#include <CLI/CLI.hpp>

#include "pipeline/stage_registry.h"

namespace tistsl::tools {

// Registers `protocol` with its `scared`, `hamlyn` and `synthetic` subcommands; the registry must
// outlive the parse.
void add_protocol_command(CLI::App& app, pipeline::StageRegistry& registry);

}  // namespace tistsl::tools
