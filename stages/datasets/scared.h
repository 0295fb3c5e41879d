// The SCARED raw release (MICCAI 2019 EndoVis, da Vinci Xi endoscope) as a Dataset.
//
// Layout: `dataset_N/keyframe_M/` with `endoscope_calibration.yaml` (M1 D1 M2 D2 R T, T in mm),
// `Left_Image.png` + `Right_Image.png` (UNRECTIFIED keyframe pair), `left_depth_map.tiff` (XYZ in
// mm in the unrectified left camera, see stages/geometry/scared_depth.h) and `data/rgb.mp4` (the
// keyframe's video, left in the top 1024 rows, right in the bottom, 1280x2048). `root` may be the
// release folder (keyframes found up to three levels down, e.g. `train/dataset_1/keyframe_2`),
// one dataset_N folder or one keyframe_M folder.
//
// Per keyframe, with the keyframe's calibration and RectifyOptions:
//   - sequence "dataset_N/keyframe_M": one frame, the pair rectified, ground truth = the XYZ map
//     turned into rectified left disparity (scared_points_to_disparity; labelled when the TIFF
//     exists); frame name "dataset_N_keyframe_M";
//   - sequence "dataset_N/keyframe_M/video" (when data/rgb.mp4 exists and video is on): the video
//     split top-bottom and rectified, unlabelled, frames "frame_%06d". With video_ground_truth,
//     frames whose `data/scene_points/scene_pointsNNNNNN.tiff` (or `data/scene_pointsNNNNNN.tiff`)
//     exists carry ground truth from it (NNNNNN = the video frame index); SCARED derives those from
//     the robot kinematics, which is why the paper trains on keyframes only and it is off by
//     default.
// The "dataset_N/" prefix is left out when the keyframe's parent folder is not named dataset_N.
// Both sequences report the rectified geometry (f, baseline in mm, Q). Opening decodes each
// keyframe's left image once (for its size) and computes its rectification maps.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "stages/datasets/dataset.h"
#include "stages/geometry/rectification.h"

namespace tistsl::stages {

// The subjects (dataset_N) the paper trains and evaluates on.
std::vector<int> scared_paper_subjects();

struct ScaredOptions {
  std::vector<int> subjects;         // dataset numbers N to open; empty = all
  std::vector<int> keyframes;        // keyframe numbers M to open; empty = all
  bool video = true;                 // open data/rgb.mp4 as an unlabelled sequence
  std::size_t max_video_frames = 0;  // first N video frames; 0 = all
  bool video_ground_truth = false;   // label video frames from data/scene_points*.tiff
  RectifyOptions rectify;            // rectification of the keyframe pair and the video
};

// True when `root` is, or holds (up to three levels down), a keyframe folder: one with
// endoscope_calibration.yaml and Left_Image.png or data/rgb.mp4.
bool looks_like_scared(const std::string& root);

// Throws std::runtime_error("SCARED dataset 'ROOT': RULE") when no keyframe folder is found or
// none is left after the subject and keyframe selection, or as read_calibration and
// open_stereo_directory do for a bad calibration or video.
Dataset open_scared(const std::string& root, const ScaredOptions& options = {});

}  // namespace tistsl::stages
