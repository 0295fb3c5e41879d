#include "tools/cli/config_file.h"

#include <algorithm>
#include <stdexcept>

namespace tistsl::tools {

namespace {

// The help group of the generic --config entries; a subcommand with its own --config (e.g.
// `protocol`, whose file is a protocol description) is left alone.
const char* const kConfigGroup = "Configuration";

bool has_generic_config(const CLI::App& command) {
  const CLI::Option* option = command.get_option_no_throw("--config");
  return option != nullptr && option->get_group() == kConfigGroup;
}

// The subcommand that `args[0, end)` selects; nullptr when none.
CLI::App* selected_subcommand(CLI::App& app, const std::vector<std::string>& args,
                              std::size_t end) {
  CLI::App* current = &app;
  for (std::size_t i = 0; i < end; ++i) {
    const auto found = current->get_subcommands(
        [&](const CLI::App* sub) { return sub->get_name() == args[i]; });
    if (!found.empty()) current = found.front();
  }
  return current == &app ? nullptr : current;
}

bool given_on_command_line(const std::vector<std::string>& args, const std::string& flag) {
  return std::any_of(args.begin(), args.end(), [&](const std::string& arg) {
    return arg == flag || arg.rfind(flag + "=", 0) == 0;
  });
}

// The arguments one config item stands for.
std::vector<std::string> arguments_of(const CLI::ConfigItem& item, const CLI::Option& option,
                                      const std::string& flag, const std::string& fail_prefix) {
  if (option.get_expected_max() == 0) {  // a flag: true sets it, false leaves it unset
    const std::string value = item.inputs.empty() ? "true" : item.inputs.front();
    if (value == "true" || value == "1") return {flag};
    if (value == "false" || value == "0") return {};
    throw std::invalid_argument(fail_prefix + "flag '" + item.name + "' must be true or false");
  }
  std::vector<std::string> out{flag};
  out.insert(out.end(), item.inputs.begin(), item.inputs.end());
  return out;
}

std::vector<std::string> expand_one(CLI::App& command, const std::string& path,
                                    const std::vector<std::string>& args) {
  const std::string prefix = "config '" + path + "': ";
  std::vector<CLI::ConfigItem> items;
  try {
    items = CLI::ConfigTOML().from_file(path);
  } catch (const CLI::Error& error) {
    throw std::invalid_argument(prefix + error.what());
  }
  std::vector<std::string> out;
  for (const CLI::ConfigItem& item : items) {
    if (item.name == "++" || item.name == "--") continue;  // CLI11's section markers
    if (!item.parents.empty() && item.parents.back() != command.get_name()) {
      throw std::invalid_argument(prefix + "section [" + item.parents.back() + "] is not `" +
                                  command.get_name() + "`");
    }
    const std::string flag = "--" + item.name;
    const CLI::Option* option = command.get_option_no_throw(flag);
    if (option == nullptr || item.name == "config" || item.name == "help") {
      throw std::invalid_argument(prefix + "'" + item.name + "' is not an option of `" +
                                  command.get_name() + "`");
    }
    if (given_on_command_line(args, flag)) continue;  // the command line overrides the file
    const auto extra = arguments_of(item, *option, flag, prefix);
    out.insert(out.end(), extra.begin(), extra.end());
  }
  return out;
}

}  // namespace

void add_config_option_to_subcommands(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->get_option_no_throw("--config") == nullptr) {
      sub->add_option("--config", "TOML/INI file of this command's long options (keys without "
                                  "dashes); flags on the command line override it")
          ->group(kConfigGroup);
    }
    add_config_option_to_subcommands(*sub);
  }
}

std::vector<std::string> expand_config_files(CLI::App& app, const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string path;
    if (args[i] == "--config" && i + 1 < args.size()) {
      path = args[i + 1];
    } else if (args[i].rfind("--config=", 0) == 0) {
      path = args[i].substr(9);
    } else {
      out.push_back(args[i]);
      continue;
    }
    CLI::App* command = selected_subcommand(app, args, i);
    if (command == nullptr) {
      throw std::invalid_argument("config '" + path + "': give --config after a subcommand");
    }
    if (!has_generic_config(*command)) {  // the subcommand reads its own --config
      out.push_back(args[i]);
      continue;
    }
    const auto expanded = expand_one(*command, path, args);
    out.insert(out.end(), expanded.begin(), expanded.end());
    if (args[i] == "--config") ++i;
  }
  return out;
}

}  // namespace tistsl::tools
