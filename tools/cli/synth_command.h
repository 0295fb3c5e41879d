// `tistsl synth`: writes a synthetic stereo endoscopy video with exact ground truth as a video
// directory (layout in stages/synth/synth_writer.h): left/right PNGs, disparity PFMs, forward
// flow .flo files, calibration.yaml and synth.json.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "stages/synth/synth_options.h"

namespace tistsl::tools {

struct SynthCommandOptions {
  std::string out;             // output directory; must be absent or empty unless force
  stages::SynthOptions synth;  // the scene, camera and rendering parameters
  bool force = false;          // replace a non-empty output directory
  bool compact = false;        // disparity as PNG16, no flow (small enough to commit)
  std::string domain;          // "source" | "target": preset of the appearance options; flags
                               // given explicitly override it; empty = the clean defaults
};

// Registers the subcommand on `app`; its callback runs run_synth.
void add_synth_command(CLI::App& app);

// Throws std::exception with one line naming the option or directory and the rule; on failure
// the output directory is left as it was.
void run_synth(const SynthCommandOptions& options);

}  // namespace tistsl::tools
