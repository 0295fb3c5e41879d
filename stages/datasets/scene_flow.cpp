#include "stages/datasets/scene_flow.h"

#include "stages/datasets/file_pair_sequence.h"
#include "stages/datasets/layout.h"
#include "stages/io/pfm.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

const char* const kKind = "Scene Flow";
const std::vector<std::string> kImageExtensions = {".png", ".webp", ".jpg"};

// The frames of `dir`/left + `dir`/right with ground truth from `truth_dir`/left/NAME.pfm.
std::vector<FilePair> frames_in(const std::string& root, const fs::path& dir,
                                const fs::path& truth_dir) {
  std::vector<FilePair> frames;
  for (const fs::path& left : list_files(dir / "left", kImageExtensions)) {
    FilePair pair;
    pair.name = left.stem().string();
    pair.left = left.string();
    pair.right = (dir / "right" / left.filename()).string();
    if (!is_file(pair.right)) {
      fail_dataset(kKind, root,
                   "left image '" + pair.left + "' has no right image '" + pair.right + "'");
    }
    const fs::path truth = truth_dir / "left" / (pair.name + ".pfm");
    if (is_file(truth)) pair.disparity = truth.string();
    frames.push_back(pair);
  }
  return frames;
}

// Every folder under `pass_dir` (itself included) that has left/ + right/, in natural order.
void find_pairs(const fs::path& dir, std::vector<fs::path>& found) {
  if (is_dir(dir / "left") && is_dir(dir / "right")) {
    found.push_back(dir);
    return;
  }
  for (const fs::path& child : list_dirs(dir)) find_pairs(child, found);
}

FilePairOptions pfm_options() {
  FilePairOptions options;
  options.read_disparity = [](const std::string& path) { return read_pfm(path); };
  return options;
}

void add_tree(Dataset& dataset, const fs::path& pass_dir) {
  std::vector<fs::path> pair_dirs;
  find_pairs(pass_dir, pair_dirs);
  for (const fs::path& dir : pair_dirs) {
    const std::string name = relative_name(pass_dir, dir);
    const fs::path truth_dir =
        fs::path(dataset.root) / "disparity" / dir.lexically_relative(pass_dir);
    std::vector<FilePair> frames = frames_in(dataset.root, dir, truth_dir);
    if (frames.empty()) continue;
    dataset.sequences.push_back(to_dataset_sequence(
        std::make_unique<FilePairSequence>(name, std::move(frames), pfm_options())));
  }
}

void add_flat(Dataset& dataset, const fs::path& pass_dir) {
  const fs::path truth_dir = fs::path(dataset.root) / "disparity";
  for (FilePair& frame : frames_in(dataset.root, pass_dir, truth_dir)) {
    const std::string name = frame.name;
    dataset.sequences.push_back(to_dataset_sequence(std::make_unique<FilePairSequence>(
        name, std::vector<FilePair>{std::move(frame)}, pfm_options())));
  }
}

}  // namespace

bool looks_like_scene_flow(const std::string& root) {
  const fs::path dir(root);
  return is_dir(dir / "frames_cleanpass") || is_dir(dir / "frames_finalpass") ||
         is_dir(dir / "RGB_cleanpass") || is_dir(dir / "RGB_finalpass");
}

Dataset open_scene_flow(const std::string& root, const SceneFlowOptions& options) {
  const std::string pass = options.final_pass ? "finalpass" : "cleanpass";
  const fs::path tree = fs::path(root) / ("frames_" + pass);
  const fs::path flat = fs::path(root) / ("RGB_" + pass);
  Dataset dataset;
  dataset.kind = "sceneflow";
  dataset.root = root;
  if (is_dir(tree)) {
    add_tree(dataset, tree);
  } else if (is_dir(flat)) {
    add_flat(dataset, flat);
  } else {
    fail_dataset(kKind, root, "expected frames_" + pass + "/ or RGB_" + pass + "/");
  }
  if (dataset.sequences.empty()) {
    fail_dataset(
        kKind, root,
        "no left/ + right/ images under " + (is_dir(tree) ? tree : flat).filename().string() + "/");
  }
  return dataset;
}

}  // namespace tistsl::stages
