// Stereo calibration files: the two cameras' intrinsics, distortion and the pose of the right
// camera relative to the left one, as OpenCV's stereoCalibrate produces them.
//
// Files are OpenCV FileStorage YAML or XML (chosen by the extension) with the keys
// `M1|K1 D1 M2|K2 D2 R T` (SCARED's `endoscope_calibration.yaml` uses M1/M2) and optionally the
// image size as `image_size: [w, h]` or `width` + `height`. Units: pixels for K, T in whatever
// unit the calibration was made in (millimetres for SCARED and Hamlyn). All functions are
// stateless and thread-safe for distinct paths.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

// The calibration of a stereo camera. x_right = R * x_left + T (right camera from left).
struct StereoCalibration {
  cv::Mat K1, D1;       // left camera matrix 3x3 and distortion 1xN (N = 4, 5, 8, 12 or 14), CV_64F
  cv::Mat K2, D2;       // right camera, as K1 and D1
  cv::Mat R, T;         // 3x3 rotation and 3x1 translation, CV_64F; T usually in mm
  cv::Size image_size;  // calibrated image size; empty when the file does not say
  std::string source;   // path the calibration was read from; empty if built in memory
};

// Reads a calibration file. Matrices are converted to CV_64F, distortion to one row, T to 3x1.
// Throws std::runtime_error with one line naming the file and the rule when it cannot be opened or
// parsed, a key is missing (naming the key, M1|K1 style) or a matrix has the wrong shape (naming
// the key, the expected and the found shape), or a value is not finite.
StereoCalibration read_calibration(const std::string& path);

// Writes `calibration` as OpenCV FileStorage (YAML unless the extension says .xml) with keys
// K1 D1 K2 D2 R T and image_size when set, atomically (temporary file + rename). Throws
// std::invalid_argument for a calibration that fails validate_calibration, std::runtime_error
// naming the file when it cannot be written.
void write_calibration(const std::string& path, const StereoCalibration& calibration);

// Throws std::invalid_argument naming `what` and the rule unless the matrices have the shapes
// documented on StereoCalibration and finite values.
void validate_calibration(const StereoCalibration& calibration, const std::string& what);

// True when the cameras are already rectified, so frames need no remap: R = I, D1 = D2 = 0,
// K1 == K2 and T along x (all within 1e-9).
bool is_rectified(const StereoCalibration& calibration);

}  // namespace tistsl::stages
