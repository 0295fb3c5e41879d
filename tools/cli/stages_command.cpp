#include "tools/cli/stages_command.h"

#include <iomanip>
#include <iostream>
#include <memory>

#include "pipeline/plugins.h"

namespace tistsl::tools {

void run_stages(pipeline::StageRegistry& registry, const std::vector<std::string>& plugins,
                std::ostream& out) {
  for (const std::string& plugin : plugins) pipeline::load_plugin(registry, plugin);
  for (const pipeline::StageInfo& stage : registry.list()) {
    out << std::left << std::setw(14) << stages::kind_name(stage.kind) << std::setw(18)
        << stage.name << stage.description;
    if (stage.origin != "built-in") out << " [plugin " << stage.origin << "]";
    out << "\n";
  }
}

void add_stages_command(CLI::App& app, pipeline::StageRegistry& registry) {
  auto plugins = std::make_shared<std::vector<std::string>>();
  CLI::App* command = app.add_subcommand("stages", "list the registered pipeline stages");
  command->add_option("--plugin", *plugins, "stage plugin (shared library); repeatable");
  command->callback([plugins, &registry] { run_stages(registry, *plugins, std::cout); });
}

}  // namespace tistsl::tools
