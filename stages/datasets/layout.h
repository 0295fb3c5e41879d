// Folder-layout helpers shared by the dataset adapters: listing files and folders in natural
// order (natural_less of stages/video/image_sequence.h), matching numbered names, the one-line
// error every adapter throws, and the geometry of an already rectified camera pair.
//
// All functions are stateless and thread-safe.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "stages/geometry/depth.h"

namespace tistsl::stages {

// Regular files directly in `dir` whose extension (lower-cased, with the dot) is one of
// `extensions`, in natural order of their file names. Empty when `dir` is not a directory.
std::vector<std::filesystem::path> list_files(const std::filesystem::path& dir,
                                              const std::vector<std::string>& extensions);

// Sub-folders directly in `dir`, in natural order of their names; empty when `dir` is not one.
std::vector<std::filesystem::path> list_dirs(const std::filesystem::path& dir);

// `root` made absolute and lexically normal, without a trailing separator, so that filename()
// names the folder itself.
std::filesystem::path normal_path(const std::string& root);

bool is_dir(const std::filesystem::path& path);
bool is_file(const std::filesystem::path& path);

// The number N of a name "PREFIXN" (e.g. "dataset_3" with prefix "dataset_" -> 3); nullopt when
// the name does not start with the prefix or the rest is not all digits.
std::optional<int> numbered_name(const std::string& name, const std::string& prefix);

// The first of `candidates` (file names) that exists as a regular file in `dir`.
std::optional<std::filesystem::path> first_existing(const std::filesystem::path& dir,
                                                    const std::vector<std::string>& candidates);

// The numbers of a text field such as Middlebury's "[f 0 cx; 0 f cy; 0 0 1]": whitespace, '[', ']',
// ';' and ',' separate them. Empty when any other token is not a number.
std::vector<double> parse_numbers(std::string text);

// `path` relative to `root` with '/' separators; the folder's own name when they are the same.
std::string relative_name(const std::filesystem::path& root, const std::filesystem::path& path);

// Throws std::runtime_error("KIND dataset 'ROOT': RULE"), the one error line of every adapter.
[[noreturn]] void fail_dataset(const std::string& kind, const std::string& root,
                               const std::string& rule);

// The geometry of an already rectified pair with focal length f (px), principal point (cx, cy),
// baseline (mm) and doffs = cx_right - cx_left (px, Middlebury 2014): Q maps (x, y, d) to
// depth = f * baseline / (d + doffs). Throws std::invalid_argument unless f and baseline are
// finite and positive.
StereoGeometry rectified_geometry(double focal_px, double cx, double cy, double baseline_mm,
                                  double doffs = 0.0);

}  // namespace tistsl::stages
