// Files that evaluation reads: folders of per-frame disparity (or flow, or left images), one
// sub-folder per sequence or the frames of one sequence directly, frames in natural order.
//
// A folder that itself holds matching files is one sequence named after the folder; otherwise
// each sub-folder holding matching files is a sequence named after it (sub-folders without any
// are ignored). Natural order compares digit runs by value ("f2" < "f10"). Stateless, thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace tistsl::stages {

struct FileSequence {
  std::string name;                // sequence name
  std::vector<std::string> files;  // full paths, natural order
  bool direct = false;             // the folder held the frames itself (no sub-folders)
};

// Lower-case extensions with the dot.
extern const std::vector<std::string> kDisparityExtensions;  // .pfm .png .tif .tiff
extern const std::vector<std::string> kFlowExtensions;       // .flo
extern const std::vector<std::string> kImageExtensions;      // .png .jpg .jpeg .bmp .ppm .tif .tiff
extern const std::vector<std::string> kConfidenceExtensions;  // .png .pfm

// The sequences in `folder` (see above), in natural order of their names. `what` names the folder
// in errors: throws std::runtime_error("WHAT folder 'X': ...") when it is missing, not a folder,
// or holds no matching file at either level.
std::vector<FileSequence> list_file_sequences(const std::string& folder,
                                              const std::vector<std::string>& extensions,
                                              const std::string& what);

// Reads a disparity map (pixels, values as stored, so negative and non-finite values stay) by
// extension: .pfm (1 channel), .png (16-bit, value / 256), .tif/.tiff (float32, 1 channel).
// Throws std::runtime_error naming the file and the rule when it cannot be read, has another
// extension or more than one channel.
cv::Mat read_disparity_file(const std::string& path);

// Reads a confidence map W in [0, 1] as CV_32FC1 by extension: .png with 8-bit (v / 255) or
// 16-bit samples (v / 65535, what `tistsl infer --mode bidirectional` writes to confidence/), or
// .pfm whose every value is finite and within [0, 1]. Throws std::runtime_error("confidence
// 'PATH': RULE") when it cannot be read, has another extension, more than one channel, another
// sample depth or a value outside the rule (its position named).
cv::Mat read_confidence_file(const std::string& path);

}  // namespace tistsl::stages
