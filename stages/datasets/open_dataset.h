// Opens any supported dataset by kind, or detects the kind from the folder layout.
//
// Kinds: "scared", "hamlyn", "kitti", "sceneflow", "middlebury", and "auto", which tries them in
// that order (each adapter's looks_like_* test; the layouts do not overlap) and takes the first
// that matches. Thread-safe for distinct roots.
#pragma once

#include <string>
#include <vector>

#include "stages/datasets/dataset.h"
#include "stages/datasets/hamlyn.h"
#include "stages/datasets/kitti.h"
#include "stages/datasets/middlebury.h"
#include "stages/datasets/scared.h"
#include "stages/datasets/scene_flow.h"

namespace tistsl::stages {

// Every adapter's options; only the chosen adapter's are used.
struct DatasetOptions {
  ScaredOptions scared;
  HamlynOptions hamlyn;
  KittiOptions kitti;
  SceneFlowOptions scene_flow;
  MiddleburyOptions middlebury;
};

// The kinds open_dataset accepts besides "auto", in detection order.
std::vector<std::string> dataset_kinds();

// The kind whose layout `root` has. Throws std::runtime_error("dataset 'ROOT': ...") naming every
// layout that was expected when none matches or root is not a directory.
std::string detect_dataset_kind(const std::string& root);

// Opens `root` with the adapter for `kind` ("auto" = detect_dataset_kind). Throws
// std::invalid_argument naming the accepted kinds for an unknown kind, or as the adapter does.
Dataset open_dataset(const std::string& root, const std::string& kind = "auto",
                     const DatasetOptions& options = {});

}  // namespace tistsl::stages
