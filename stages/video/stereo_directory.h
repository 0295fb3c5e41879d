// A stereo video directory as users bring it, opened as a StereoSequence.
//
// open_stereo_directory() recognises, in this order:
//   (a) `left/` + `right/` image folders (png, jpg, jpeg, tif, tiff, bmp, ppm), paired in natural
//       order ("img2" < "img10"); frame names are the left files' stems;
//   (b) `left.EXT` + `right.EXT` videos (EXT = mp4, avi, mkv, mov);
//   (c) one stacked video (`rgb.mp4`, as SCARED ships it, or the directory's only video file),
//       split by StereoInputOptions::layout; frame names are "frame_%06d", the index in the
//       video before range and stride.
// `path` may also name a single video file, taken as case (c).
// Optional ground truth beside them: `disparity/NAME.{pfm,png,tiff,tif}` (PNG = KITTI PNG16,
// value / 256) and `flow/NAME.flo`, matched by frame name; a missing file means no ground truth
// for that frame, NaN or inf in it become 0 (unknown).
// Calibration: StereoInputOptions::calibration, else `calibration.yaml` or
// `endoscope_calibration.yaml` in the directory. With one, frames are rectified on read (unless
// is_rectified() or rectify_enabled is false) and geometry() returns the rectified geometry; ground
// truth is taken to be in the rectified frame already.
// Images: 8-bit BGR, alpha dropped, grey expanded; 16-bit images are scaled to 8 bits (/257).
#pragma once

#include <string>
#include <vector>

#include "stages/geometry/rectification.h"
#include "stages/video/stack_layout.h"  // StackLayout, parse_stack_layout
#include "stages/video/stereo_sequence.h"

namespace tistsl::stages {

struct StereoInputOptions {
  FrameRange range;                         // frames to take, applied before anything is read
  StackLayout layout = StackLayout::kNone;  // required for a single stacked video
  std::string calibration;                  // calibration file; empty = look for calibration.yaml /
                                            // endoscope_calibration.yaml in the directory
  RectifyOptions rectify;                   // used when a calibration is found
  bool rectify_enabled = true;  // false = return frames as stored even with a calibration
};

// Opens the directory (or single video file) `path`. Validates what it can up front (folders
// present and non-empty, equal left/right frame counts, equal sizes of the first pair, video
// opens, even stacked height/width, calibration keys and shapes) and throws std::runtime_error
// with one line naming the path and the rule; later frames are checked as they are read.
SequencePtr open_stereo_directory(const std::string& path, const StereoInputOptions& options = {});

// The calibration file open_stereo_directory would use for `path`: `explicit_path` when set,
// else the first of calibration.yaml, endoscope_calibration.yaml in the directory (the video's
// directory when `path` is a file); empty when there is none.
std::string find_calibration(const std::string& path, const std::string& explicit_path = {});

// The indices into a sequence of `count` frames that `range` selects. `last` beyond the end is
// clamped. Throws std::invalid_argument naming `what` for stride 0, last <= first (last != 0) or
// first >= count.
std::vector<std::size_t> select_frames(const FrameRange& range, std::size_t count,
                                       const std::string& what);

}  // namespace tistsl::stages
