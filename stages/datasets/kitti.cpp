#include "stages/datasets/kitti.h"

#include <map>

#include "stages/datasets/file_pair_sequence.h"
#include "stages/datasets/layout.h"
#include "stages/io/png16.h"
#include "stages/video/image_sequence.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

const char* const kKind = "KITTI";

struct Folders {
  std::string left, right, truth;
};

std::optional<Folders> folders_in(const fs::path& root, bool non_occluded) {
  if (is_dir(root / "image_2") && is_dir(root / "image_3")) {
    return Folders{"image_2", "image_3", non_occluded ? "disp_noc_0" : "disp_occ_0"};
  }
  if (is_dir(root / "colored_0") && is_dir(root / "colored_1")) {
    return Folders{"colored_0", "colored_1", non_occluded ? "disp_noc" : "disp_occ"};
  }
  return std::nullopt;
}

// "000046_10" -> ("000046", "10"); nullopt for another shape.
std::optional<std::pair<std::string, std::string>> split_stem(const std::string& stem) {
  const size_t underscore = stem.find('_');
  if (underscore == std::string::npos || underscore == 0 || underscore + 1 == stem.size()) {
    return std::nullopt;
  }
  const std::string scene = stem.substr(0, underscore);
  const std::string frame = stem.substr(underscore + 1);
  if (!numbered_name(scene, "") || !numbered_name(frame, "")) return std::nullopt;
  return std::make_pair(scene, frame);
}

}  // namespace

bool looks_like_kitti(const std::string& root) { return folders_in(root, false).has_value(); }

Dataset open_kitti(const std::string& root, const KittiOptions& options) {
  const std::optional<Folders> folders = folders_in(root, options.non_occluded);
  if (!folders) {
    fail_dataset(kKind, root,
                 "expected image_2/ + image_3/ (2015) or colored_0/ + colored_1/ (2012)");
  }
  const fs::path left_dir = fs::path(root) / folders->left;
  std::map<std::string, std::vector<FilePair>, decltype(&natural_less)> scenes(&natural_less);
  for (const fs::path& left : list_files(left_dir, {".png"})) {
    const std::string stem = left.stem().string();
    const auto parts = split_stem(stem);
    if (!parts) continue;
    FilePair pair;
    pair.name = stem;
    pair.left = left.string();
    pair.right = (fs::path(root) / folders->right / left.filename()).string();
    if (!is_file(pair.right)) {
      fail_dataset(kKind, root,
                   "left frame '" + pair.left + "' has no right frame '" + pair.right + "'");
    }
    const fs::path truth = fs::path(root) / folders->truth / left.filename();
    if (parts->second == "10" && is_file(truth)) pair.disparity = truth.string();
    scenes[parts->first].push_back(pair);
  }
  if (scenes.empty()) {
    fail_dataset(kKind, root, folders->left + "/ holds no NNNNNN_MM.png frames");
  }
  FilePairOptions sequence_options;
  sequence_options.read_disparity = [](const std::string& path) {
    return read_png16_disparity(path);
  };
  Dataset dataset;
  dataset.kind = "kitti";
  dataset.root = root;
  for (auto& [scene, frames] : scenes) {
    dataset.sequences.push_back(to_dataset_sequence(
        std::make_unique<FilePairSequence>(scene, std::move(frames), sequence_options)));
  }
  return dataset;
}

}  // namespace tistsl::stages
