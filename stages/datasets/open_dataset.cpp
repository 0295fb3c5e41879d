#include "stages/datasets/open_dataset.h"

#include <stdexcept>

#include "stages/datasets/layout.h"

namespace tistsl::stages {

std::vector<std::string> dataset_kinds() {
  return {"scared", "hamlyn", "kitti", "sceneflow", "middlebury"};
}

std::string detect_dataset_kind(const std::string& root) {
  const std::string expected =
      "expected a SCARED dataset_N/keyframe_M/ (endoscope_calibration.yaml), a Hamlyn "
      "rectifiedXX/ (image01/ + image02/), KITTI image_2/ + image_3/ or colored_0/ + colored_1/, "
      "Scene Flow frames_cleanpass/ or RGB_cleanpass/, or Middlebury scene folders (im0.png + "
      "im1.png, im2.png + im6.png, im3.png + im4.png)";
  if (!is_dir(root))
    throw std::runtime_error("dataset '" + root + "': not a directory; " + expected);
  if (looks_like_scared(root)) return "scared";
  if (looks_like_hamlyn(root)) return "hamlyn";
  if (looks_like_kitti(root)) return "kitti";
  if (looks_like_scene_flow(root)) return "sceneflow";
  if (looks_like_middlebury(root)) return "middlebury";
  throw std::runtime_error("dataset '" + root + "': no known layout; " + expected);
}

Dataset open_dataset(const std::string& root, const std::string& kind,
                     const DatasetOptions& options) {
  if (kind == "auto") return open_dataset(root, detect_dataset_kind(root), options);
  if (kind == "scared") return open_scared(root, options.scared);
  if (kind == "hamlyn") return open_hamlyn(root, options.hamlyn);
  if (kind == "kitti") return open_kitti(root, options.kitti);
  if (kind == "sceneflow") return open_scene_flow(root, options.scene_flow);
  if (kind == "middlebury") return open_middlebury(root, options.middlebury);
  std::string accepted = "auto";
  for (const std::string& name : dataset_kinds()) accepted += ", " + name;
  throw std::invalid_argument("dataset kind must be one of " + accepted + ", got '" + kind + "'");
}

}  // namespace tistsl::stages
