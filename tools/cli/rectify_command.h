// `tistsl rectify`: a rectified copy of a stereo video directory.
//
// Reads INPUT as open_stereo_directory does (left/ + right/, left.mp4 + right.mp4, or one
// stacked video with --layout), rectifies every selected frame with the calibration and writes
// OUT/left/NAME.png, OUT/right/NAME.png, ground truth found beside the input as
// OUT/disparity/NAME.pfm and OUT/flow/NAME.flo, OUT/calibration.yaml (the rectified cameras:
// is_rectified() holds for it) and OUT/rectification.json (R1 R2 P1 P2 Q, f, baseline, units).
// Prints the vertical-disparity check of the first frame before and after rectification.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <string>

namespace tistsl::tools {

struct RectifyCommandOptions {
  std::string input;        // stereo video directory or stacked video file
  std::string out;          // output directory; must not exist or be empty
  std::string calibration;  // calibration file; default: calibration.yaml in the input
  double alpha = 0.0;       // cv::stereoRectify alpha: 0 = valid pixels only, 1 = all, -1 = default
  std::string layout = "none";  // top-bottom | side-by-side | none (for one stacked video)
  std::size_t first = 0;        // first frame, 0-based
  std::size_t last = 0;         // one past the last frame; 0 = to the end
  std::size_t stride = 1;       // every stride-th frame
};

// Registers the subcommand on `app`; its callback runs run_rectify.
void add_rectify_command(CLI::App& app);

// Throws std::exception with one line naming the input and the rule on any failure. Output is
// written into a hidden staging directory beside OUT and renamed into place at the end, so on
// failure OUT is left as it was and nothing half-written remains.
void run_rectify(const RectifyCommandOptions& options);

}  // namespace tistsl::tools
