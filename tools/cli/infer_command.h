// `tistsl infer [INPUT] --out DIR`: disparity (and depth, confidence, pictures, video, point
// clouds, run.json) for every frame of a stereo video, through the online (ip | fvp) or the
// offline bidirectional graph (pipeline/inference_graph.h).
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/stage_registry.h"
#include "stages/video/stereo_sequence.h"
#include "tools/cli/matcher_flags.h"

namespace tistsl::tools {

// The embedded sample run when INPUT is omitted: data/sample_video/ in the source tree.
std::string sample_video_dir();

struct InferOptions {
  std::string input;                    // video directory / dataset root; empty = the sample
  std::string source = "directory";     // source stage: directory | dataset | synthetic | plugin
  std::string out = "tistsl_out";       // run directory
  MatcherFlags network;                 // matcher, weights, mode, iters, precision, device
  int threads = 0;                      // 0 = every core
  std::vector<std::string> plugins;     // shared libraries loaded before stages are resolved
  std::vector<std::string> transforms;  // frame transform stages, in order
  std::vector<std::string> post;        // extra post-process stages, before depth and colour
  std::vector<std::string> settings;    // KEY=VALUE stage options (e.g. sgbm.block_size=7)
  std::size_t first = 0;                // first frame
  std::size_t last = 0;                 // one past the last frame; 0 = the end
  std::size_t stride = 1;               // every stride-th frame
  std::string layout = "none";          // stacked video: top-bottom | side-by-side
  std::string calibration;              // calibration file (else calibration.yaml in INPUT)
  bool no_rectify = false;              // ignore the calibration's rectification
  std::size_t window = 4;               // bidirectional: frames per window (paper: 4)
  std::size_t max_in_flight = 0;        // frames in flight; 0 = 4 online, 2 * window offline
  double eps = 10.0;                    // ST-CFM sharpness, 1/px (paper: 10)
  double tau = 1.0;                     // ST-CFM threshold, px (paper: 1)
  bool png16 = false;                   // also disparity/NAME.png (KITTI PNG16)
  bool ply = false;                     // pointcloud/NAME.ply
  bool no_vis = false;                  // no vis/NAME.png
  bool no_video = false;                // no vis/video.mp4
  double fps = 10.0;                    // video frame rate
};

// Registers `infer` on `app`; the registry must outlive the parse.
void add_infer_command(CLI::App& app, pipeline::StageRegistry& registry);

// Throws std::exception with one line naming the input and the rule; leaves no half-written
// file under a final name (run.json is written last, only on success).
void run_infer(const InferOptions& options, pipeline::StageRegistry& registry);

// run_infer on an already opened `sequence` (a dataset's, say): options.input and options.source
// are only recorded in run.json (`input` names the sequence there) and options.plugins are not
// loaded (the caller loads them once). Used by run_infer and `tistsl protocol`.
void run_infer_on(const InferOptions& options, pipeline::StageRegistry& registry,
                  stages::StereoSequence& sequence, const std::string& input);

}  // namespace tistsl::tools
