#include "stages/datasets/middlebury.h"

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

#include "stages/datasets/file_pair_sequence.h"
#include "stages/datasets/layout.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

const char* const kKind = "Middlebury";

// The files of one scene folder; `scale` = 0 for PFM ground truth.
struct Scene {
  fs::path dir;
  std::string left, right;
  std::optional<fs::path> truth;
  double scale = 0.0;
  bool is_2014 = false;
};

std::optional<Scene> scene_in(const fs::path& dir) {
  Scene scene;
  scene.dir = dir;
  if (is_file(dir / "im0.png") && is_file(dir / "im1.png")) {
    scene.left = "im0.png";
    scene.right = "im1.png";
    scene.truth = first_existing(dir, {"disp0.pfm", "disp0GT.pfm"});
    scene.is_2014 = true;
    return scene;
  }
  if (is_file(dir / "im2.png") && is_file(dir / "im6.png")) {
    scene.left = "im2.png";
    scene.right = "im6.png";
    scene.truth = first_existing(dir, {"disp2.png", "disp2.pgm"});
    if (scene.truth) scene.scale = scene.truth->extension() == ".png" ? 4.0 : 8.0;
    return scene;
  }
  if (is_file(dir / "im3.png") && is_file(dir / "im4.png")) {
    scene.left = "im3.png";
    scene.right = "im4.png";
    scene.truth = first_existing(dir, {"disp3.pgm"});
    scene.scale = 16.0;
    return scene;
  }
  return std::nullopt;
}

// The scenes at the first depth (root, its children, its grandchildren) that has any.
std::vector<Scene> find_scenes(const fs::path& root) {
  if (auto scene = scene_in(root)) return {*scene};
  std::vector<fs::path> level = list_dirs(root);
  for (int depth = 1; depth <= 2; ++depth) {
    std::vector<Scene> scenes;
    std::vector<fs::path> next;
    for (const fs::path& dir : level) {
      if (auto scene = scene_in(dir)) scenes.push_back(*scene);
      for (const fs::path& child : list_dirs(dir)) next.push_back(child);
    }
    if (!scenes.empty()) return scenes;
    level = next;
  }
  return {};
}

// calib.txt: `key=value` lines; cam0 = [f 0 cx; 0 f cy; 0 0 1], baseline (mm), doffs (px).
StereoGeometry read_calib(const std::string& root, const fs::path& path) {
  std::ifstream in(path);
  if (!in) fail_dataset(kKind, root, "cannot open '" + path.string() + "'");
  std::map<std::string, std::string> fields;
  std::string line;
  while (std::getline(in, line)) {
    const size_t equals = line.find('=');
    if (equals != std::string::npos) fields[line.substr(0, equals)] = line.substr(equals + 1);
  }
  const std::vector<double> cam0 = parse_numbers(fields["cam0"]);
  const std::vector<double> baseline = parse_numbers(fields["baseline"]);
  const std::vector<double> doffs = parse_numbers(fields.count("doffs") ? fields["doffs"] : "0");
  if (cam0.size() != 9 || baseline.size() != 1 || doffs.size() != 1) {
    fail_dataset(kKind, root,
                 "'" + path.string() +
                     "' must hold cam0 = [9 numbers], baseline = number and optionally doffs");
  }
  try {
    return rectified_geometry(cam0[0], cam0[2], cam0[5], baseline[0], doffs[0]);
  } catch (const std::invalid_argument& e) {
    fail_dataset(kKind, root, "'" + path.string() + "': " + e.what());
  }
}

DatasetSequence open_scene(const std::string& root, const Scene& scene, double scale_override) {
  FilePair pair;
  pair.name = scene.dir.filename().string();
  pair.left = (scene.dir / scene.left).string();
  pair.right = (scene.dir / scene.right).string();
  FilePairOptions options;
  if (scene.truth) {
    pair.disparity = scene.truth->string();
    const double scale = scale_override > 0.0 ? scale_override : scene.scale;
    if (scene.is_2014) {
      options.read_disparity = [](const std::string& path) { return read_pfm(path); };
    } else {
      options.read_disparity = [scale](const std::string& path) {
        return read_scaled_disparity(path, scale);
      };
    }
  }
  if (scene.is_2014 && is_file(scene.dir / "calib.txt")) {
    options.geometry = read_calib(root, scene.dir / "calib.txt");
  }
  return to_dataset_sequence(std::make_unique<FilePairSequence>(
      relative_name(root, scene.dir), std::vector<FilePair>{pair}, std::move(options)));
}

}  // namespace

bool looks_like_middlebury(const std::string& root) { return !find_scenes(root).empty(); }

Dataset open_middlebury(const std::string& root, const MiddleburyOptions& options) {
  if (!std::isfinite(options.disparity_scale) || options.disparity_scale < 0.0) {
    throw std::invalid_argument(
        "Middlebury disparity scale must be finite and >= 0 (0 = auto), got " +
        std::to_string(options.disparity_scale));
  }
  if (!is_dir(root)) fail_dataset(kKind, root, "not a directory");
  const std::vector<Scene> scenes = find_scenes(normal_path(root));
  if (scenes.empty()) {
    fail_dataset(kKind, root,
                 "no scene folder (expected im0.png + im1.png, im2.png + im6.png or im3.png + "
                 "im4.png in it, its sub-folders or theirs)");
  }
  Dataset dataset;
  dataset.kind = "middlebury";
  dataset.root = root;
  for (const Scene& scene : scenes) {
    dataset.sequences.push_back(open_scene(root, scene, options.disparity_scale));
  }
  return dataset;
}

}  // namespace tistsl::stages
