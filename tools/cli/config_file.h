// `--config FILE` for every subcommand: a TOML or INI file of the subcommand's long options
// (`iters = 8`, `precision = "bf16"`, `ply = true`, `data = ["a", "b"]`; keys without the
// leading dashes, optionally under a `[infer]`-style section named after the subcommand).
//
// CLI11 2.1 reads config files on the top-level app only, so the file is expanded into ordinary
// arguments before parsing: its options are inserted where `--config FILE` stood, except those
// also given on the command line, which therefore override the file. Not thread-safe (reads
// the app's option table).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace tistsl::tools {

// Adds a `--config FILE` entry (help text only; expand_config_files consumes it) to every
// subcommand of `app`, recursively, except those that define their own `--config`.
void add_config_option_to_subcommands(CLI::App& app);

// `args` (argv without the program name, in order) with each `--config FILE` / `--config=FILE`
// replaced by the options FILE sets for the subcommand given before it (left as it is for a
// subcommand with its own --config). Throws
// std::invalid_argument("config 'FILE': RULE") for an unreadable or malformed file, a key that is
// not a long option of that subcommand, a section named after another subcommand, a positional
// argument, a flag whose value is not true/false, or `--config` before any subcommand.
std::vector<std::string> expand_config_files(CLI::App& app, const std::vector<std::string>& args);

}  // namespace tistsl::tools
