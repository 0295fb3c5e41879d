// A small synthetic stereo video (stages/synth) for tests that train or infer on one, written
// once per test binary and name under the scratch directory.
#pragma once

#include <map>
#include <string>

#include "stages/synth/synth_writer.h"
#include "tests/test_paths.h"

namespace tistsl::testing {

// `frames` frames of 128x96 with exact disparity; returns the video folder.
inline const std::string& synthetic_test_video(const std::string& name, int frames) {
  static std::map<std::string, std::string> written;
  const auto it = written.find(name);
  if (it != written.end()) return it->second;
  const std::string path = program_scratch_dir(name) + "/video";
  stages::SynthOptions options;
  options.width = 128;
  options.height = 96;
  options.frames = frames;
  stages::write_synthetic_video(path, options, false);
  return written.emplace(name, path).first->second;
}

}  // namespace tistsl::testing
