// `tistsl stages [--plugin lib.so]`: every registered stage with its kind and a one-line
// description.
#pragma once

#include <CLI/CLI.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "pipeline/stage_registry.h"

namespace tistsl::tools {

// Registers `stages` on `app`; the registry must outlive the parse.
void add_stages_command(CLI::App& app, pipeline::StageRegistry& registry);

// Loads `plugins` into `registry`, then prints one line per stage: kind, name, description and,
// for plugin stages, "[plugin PATH]".
void run_stages(pipeline::StageRegistry& registry, const std::vector<std::string>& plugins,
                std::ostream& out);

}  // namespace tistsl::tools
