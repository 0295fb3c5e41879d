// Writes a synthetic stereo video (stages/synth/synthetic_video.h) as a video directory that
// open_stereo_directory() reads back with its ground truth and calibration:
//   DIR/left/NAME.png, DIR/right/NAME.png  8-bit BGR PNG, NAME = synth_frame_name(t)
//   DIR/disparity/NAME.pfm                 left disparity, px, 0 = unknown (match outside); only
//                                          for the labelled frames (label_every, label_first)
//   DIR/flow/NAME.flo                      forward flow of the left view from NAME to the next
//                                          frame, px; none for the last frame, and no folder
//                                          when the labels are sparse
//   DIR/highlight/NAME.png                 8-bit masks, 255 = yes: specular highlight (left
//   DIR/low_texture/NAME.png               pixel or its match), flat-texture tissue, and
//   DIR/instrument/NAME.png                instrument (only when there are instruments)
//   DIR/calibration.yaml                   rectified: K1 = K2, D = 0, R = I, T = (-B, 0, 0) mm,
//                                          image_size (stages/geometry/calibration.h)
//   DIR/synth.json                         every option (units in the names), the focal length
//                                          used and the frame names
// With `compact` the ground truth is stored small enough to commit: disparity as KITTI PNG16
// (DIR/disparity/NAME.png, value = round(256 d), so 1/512 px rounding) and no flow folder.
// The same options give byte-identical files. Threading: one call renders with
// cv::parallel_for_; concurrent calls must use different directories.
#pragma once

#include <string>

#include "stages/synth/synth_options.h"

namespace tistsl::stages {

// Builds the directory under a temporary sibling (DIR.tmp-...) and renames it into place at the
// end, so DIR never holds half a video. Throws std::invalid_argument for bad options (before
// anything is written), std::runtime_error naming DIR and the rule when DIR exists and is not an
// empty directory (unless `force`, which replaces it), or when a file cannot be written; the
// temporary directory is removed on failure.
void write_synthetic_video(const std::string& dir, const SynthOptions& options, bool force,
                           bool compact = false);

}  // namespace tistsl::stages
