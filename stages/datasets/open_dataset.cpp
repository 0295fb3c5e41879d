#include "stages/datasets/open_dataset.h"

#include <stdexcept>

#include "stages/datasets/layout.h"

namespace tistsl::stages {

namespace {

// One entry per dataset: its kind, its layout as the detection error names it, the test of a
// root for that layout and the opener. A new dataset is one entry here (and its options in
// DatasetOptions); the kinds, the detection order and the error messages follow from the list.
struct DatasetAdapter {
  const char* kind;
  const char* layout;
  bool (*looks_like)(const std::string& root);
  Dataset (*open)(const std::string& root, const DatasetOptions& options);
};

const std::vector<DatasetAdapter>& adapters() {
  static const std::vector<DatasetAdapter> table = {
      {"scared", "a SCARED dataset_N/keyframe_M/ (endoscope_calibration.yaml)", looks_like_scared,
       [](const std::string& root, const DatasetOptions& o) {
         return open_scared(root, o.scared);
       }},
      {"hamlyn", "a Hamlyn rectifiedXX/ (image01/ + image02/)", looks_like_hamlyn,
       [](const std::string& root, const DatasetOptions& o) {
         return open_hamlyn(root, o.hamlyn);
       }},
      {"kitti", "KITTI image_2/ + image_3/ or colored_0/ + colored_1/", looks_like_kitti,
       [](const std::string& root, const DatasetOptions& o) { return open_kitti(root, o.kitti); }},
      {"sceneflow", "Scene Flow frames_cleanpass/ or RGB_cleanpass/", looks_like_scene_flow,
       [](const std::string& root, const DatasetOptions& o) {
         return open_scene_flow(root, o.scene_flow);
       }},
      {"middlebury",
       "Middlebury scene folders (im0.png + im1.png, im2.png + im6.png, im3.png + im4.png)",
       looks_like_middlebury,
       [](const std::string& root, const DatasetOptions& o) {
         return open_middlebury(root, o.middlebury);
       }},
  };
  return table;
}

// "expected A, B, ... or Z": every layout, for an error that found none.
std::string expected_layouts() {
  std::string text = "expected ";
  const std::vector<DatasetAdapter>& all = adapters();
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i > 0) text += i + 1 == all.size() ? ", or " : ", ";
    text += all[i].layout;
  }
  return text;
}

}  // namespace

std::vector<std::string> dataset_kinds() {
  std::vector<std::string> kinds;
  for (const DatasetAdapter& adapter : adapters()) kinds.push_back(adapter.kind);
  return kinds;
}

std::string detect_dataset_kind(const std::string& root) {
  if (!is_dir(root)) {
    throw std::runtime_error("dataset '" + root + "': not a directory; " + expected_layouts());
  }
  for (const DatasetAdapter& adapter : adapters()) {
    if (adapter.looks_like(root)) return adapter.kind;
  }
  throw std::runtime_error("dataset '" + root + "': no known layout; " + expected_layouts());
}

Dataset open_dataset(const std::string& root, const std::string& kind,
                     const DatasetOptions& options) {
  if (kind == "auto") return open_dataset(root, detect_dataset_kind(root), options);
  for (const DatasetAdapter& adapter : adapters()) {
    if (kind == adapter.kind) return adapter.open(root, options);
  }
  std::string accepted = "auto";
  for (const std::string& name : dataset_kinds()) accepted += ", " + name;
  throw std::invalid_argument("dataset kind must be one of " + accepted + ", got '" + kind + "'");
}

}  // namespace tistsl::stages
