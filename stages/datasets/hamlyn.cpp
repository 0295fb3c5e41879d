#include "stages/datasets/hamlyn.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "stages/datasets/file_pair_sequence.h"
#include "stages/datasets/layout.h"
#include "stages/geometry/depth.h"
#include "stages/io/png16.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

const char* const kKind = "Hamlyn";
const std::vector<std::string> kImageExtensions = {".jpg", ".jpeg", ".png"};

struct Intrinsics {
  double f = 0.0, cx = 0.0, cy = 0.0;
  double baseline_mm = 0.0;  // 0 = not in the file
};

bool is_sequence(const fs::path& dir) { return is_dir(dir / "image01") && is_dir(dir / "image02"); }

std::vector<fs::path> find_sequences(const fs::path& root) {
  if (is_sequence(root)) return {root};
  std::vector<fs::path> found;
  for (const fs::path& dir : list_dirs(root)) {
    if (is_sequence(dir)) found.push_back(dir);
  }
  return found;
}

Intrinsics read_intrinsics(const std::string& root, const fs::path& path) {
  std::ifstream in(path);
  if (!in) fail_dataset(kKind, root, "cannot open '" + path.string() + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::vector<double> values = parse_numbers(buffer.str());
  const int cols = values.size() == 9 ? 3 : 4;
  if ((values.size() != 9 && values.size() != 12) || !(values[0] > 0.0)) {
    fail_dataset(
        kKind, root,
        "'" + path.string() + "' must hold a 3x3 K or a 3x4 P (9 or 12 numbers, K(0,0) > 0)");
  }
  Intrinsics intrinsics;
  intrinsics.f = values[0];
  intrinsics.cx = values[2];
  intrinsics.cy = values[cols + 2];
  if (cols == 4 && values[3] != 0.0) intrinsics.baseline_mm = std::abs(values[3] / values[0]);
  return intrinsics;
}

// depth01 PNG (uint16 mm) -> disparity f * B / depth inside Hamlyn's valid range, else 0.
cv::Mat read_depth_as_disparity(const std::string& path, double f, double baseline_mm) {
  cv::Mat depth = read_scaled_disparity(path, 1.0);
  cv::Mat invalid = (depth < kHamlynMinDepthMm) | (depth > kHamlynMaxDepthMm);
  depth.setTo(0.0f, invalid);
  return depth_to_disparity(depth, f, baseline_mm);
}

std::vector<FilePair> frames_in(const std::string& root, const fs::path& dir, std::size_t max) {
  const std::vector<fs::path> lefts = list_files(dir / "image01", kImageExtensions);
  const std::vector<fs::path> rights = list_files(dir / "image02", kImageExtensions);
  if (lefts.empty() || lefts.size() != rights.size()) {
    fail_dataset(kKind, root,
                 "'" + dir.string() + "': image01/ has " + std::to_string(lefts.size()) +
                     " frames but image02/ has " + std::to_string(rights.size()) +
                     " (need equal and > 0)");
  }
  std::vector<FilePair> frames;
  for (std::size_t i = 0; i < lefts.size() && (max == 0 || i < max); ++i) {
    if (lefts[i].stem() != rights[i].stem()) {
      fail_dataset(kKind, root,
                   "image01/" + lefts[i].filename().string() + " is paired with image02/" +
                       rights[i].filename().string() + ": names differ");
    }
    FilePair pair{lefts[i].stem().string(), lefts[i].string(), rights[i].string(), ""};
    const fs::path depth = dir / "depth01" / (pair.name + ".png");
    if (is_file(depth)) pair.disparity = depth.string();
    frames.push_back(pair);
  }
  return frames;
}

DatasetSequence open_sequence(const std::string& root, const fs::path& dir,
                              const HamlynOptions& options) {
  const Intrinsics intrinsics = read_intrinsics(root, dir / "intrinsics.txt");
  const double baseline = options.baseline_mm > 0.0 ? options.baseline_mm : intrinsics.baseline_mm;
  std::vector<FilePair> frames = frames_in(root, dir, options.max_frames);
  const bool labelled = std::any_of(frames.begin(), frames.end(),
                                    [](const FilePair& p) { return !p.disparity.empty(); });
  if (labelled && baseline <= 0.0) {
    fail_dataset(kKind, root,
                 "'" + dir.string() +
                     "' has depth01/ but no baseline: set the baseline (mm) "
                     "explicitly, intrinsics.txt does not give one");
  }
  FilePairOptions sequence_options;
  if (baseline > 0.0) {
    sequence_options.geometry =
        rectified_geometry(intrinsics.f, intrinsics.cx, intrinsics.cy, baseline);
    const double f = intrinsics.f;
    sequence_options.read_disparity = [f, baseline](const std::string& path) {
      return read_depth_as_disparity(path, f, baseline);
    };
  }
  return to_dataset_sequence(std::make_unique<FilePairSequence>(
      dir.filename().string(), std::move(frames), std::move(sequence_options)));
}

}  // namespace

bool looks_like_hamlyn(const std::string& root) { return !find_sequences(root).empty(); }

Dataset open_hamlyn(const std::string& root, const HamlynOptions& options) {
  if (!std::isfinite(options.baseline_mm) || options.baseline_mm < 0.0) {
    throw std::invalid_argument(
        "Hamlyn baseline must be finite and >= 0 mm (0 = from the file), got " +
        std::to_string(options.baseline_mm));
  }
  std::vector<fs::path> dirs = find_sequences(normal_path(root));
  if (dirs.empty()) {
    fail_dataset(kKind, root, "no rectifiedXX folder with image01/ + image02/ (in it or below it)");
  }
  for (const std::string& wanted : options.sequences) {
    const bool present = std::any_of(dirs.begin(), dirs.end(),
                                     [&](const fs::path& d) { return d.filename() == wanted; });
    if (!present) fail_dataset(kKind, root, "no sequence '" + wanted + "'");
  }
  Dataset dataset;
  dataset.kind = "hamlyn";
  dataset.root = root;
  for (const fs::path& dir : dirs) {
    const std::string name = dir.filename().string();
    if (!options.sequences.empty() && std::find(options.sequences.begin(), options.sequences.end(),
                                                name) == options.sequences.end()) {
      continue;
    }
    dataset.sequences.push_back(open_sequence(root, dir, options));
  }
  return dataset;
}

}  // namespace tistsl::stages
