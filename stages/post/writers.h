// Built-in sinks that write a run directory (ARCHITECTURE.md section 6), one file per frame
// named after the input frame:
//   disparity/NAME.pfm   px, lossless (and disparity/NAME.png, KITTI PNG16 x256, optional)
//   depth/NAME.pfm       geometry units (mm), calibrated input only
//   confidence/NAME.png  16-bit, round(W * 65535), bidirectional runs only
//   vis/NAME.png         left | disparity | confidence
//   pointcloud/NAME.ply  binary coloured PLY in geometry units, calibrated input only
//   vis/video.mp4        the vis pictures as a video (frame order)
// Every file is written under a temporary name and renamed into place, so a failed run leaves
// nothing half-written under a final name. A frame whose field is empty (no depth without a
// calibration, no confidence online) writes nothing. The per-frame writers are kParallel (one
// path per frame); the video writer is kSerial.
#pragma once

#include <memory>
#include <string>

#include "stages/stage.h"

namespace tistsl::stages {

// The stem every output of `frame` is named by: its name, or "frame_%06d" of its index when empty.
std::string output_name(const StereoFrame& frame);

// All create the sub-folder of `out_dir` in begin(); std::runtime_error naming the file when a
// write fails.
std::unique_ptr<SinkStage> create_disparity_writer(const std::string& out_dir, bool png16 = false);
std::unique_ptr<SinkStage> create_depth_writer(const std::string& out_dir);
std::unique_ptr<SinkStage> create_confidence_writer(const std::string& out_dir);
std::unique_ptr<SinkStage> create_vis_writer(const std::string& out_dir);
std::unique_ptr<SinkStage> create_point_cloud_writer(const std::string& out_dir);

// Writes vis/video.mp4 (MPEG-4 part 2, `fps` frames per second) through vis/.video.partial.mp4,
// renamed in finish(); a run that fails removes the partial file. Throws std::runtime_error
// naming the file when the encoder cannot open it or a picture changes size, and
// std::invalid_argument unless fps is finite and > 0.
std::unique_ptr<SinkStage> create_video_writer(const std::string& out_dir, double fps = 10.0);

}  // namespace tistsl::stages
