// A synthetic stereo endoscopy video with exact ground truth: a textured, breathing and sliding
// organ-like surface (stages/synth/deforming_surface.h) seen by a moving rectified stereo pinhole
// rig (stages/synth/camera_path.h), lit by a light at the rig with view-dependent (Blinn-Phong)
// specular highlights that move between the two views, and with low-texture patches. The
// options of SynthOptions' realism block add what makes real endoscopy hard: palette and lighting
// families, a drifting light, instruments (stages/synth/instruments.h), smoke
// (stages/synth/smoke.h), motion blur, and the sensor's flicker and noise
// (stages/synth/sensor_model.h).
//
// Every pixel is ray-cast to its material point on the surface, so the ground truth is exact:
// the left disparity is where the same material point projects in the right view (f * B / Z) and
// the forward flow is where it projects in the left view of the next frame. The surface's slope
// is bounded so that it never hides part of itself; instruments are the only occluders (tissue
// hidden from the right view keeps its exact disparity). The only unknown ground truth is
// disparity whose match falls outside the right image (marked 0). Flow is given for every
// pixel, also when the point leaves the image in the next frame.
// Camera: focal length synth_focal_px(options), principal point at the image centre
// ((width - 1) / 2, (height - 1) / 2), pixel centres at integer coordinates; right camera at
// +baseline_mm along the left camera's x axis (OpenCV: R = I, T = (-B, 0, 0)).
// Immutable after construction: render() is thread-safe and spreads its rows over
// cv::parallel_for_; the same options give bit-identical frames.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "stages/geometry/depth.h"
#include "stages/synth/synth_options.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::stages {

struct SynthFrame {
  cv::Mat left;       // CV_8UC3 BGR
  cv::Mat right;      // CV_8UC3 BGR
  cv::Mat disparity;  // CV_32FC1 left disparity, px (left x matches right x - d); 0 = unknown
  cv::Mat flow;       // CV_32FC2 forward flow of the left view to frame t + 1, px; empty for
                      // the last frame
  cv::Mat highlight;  // CV_8UC1, 255 where a specular highlight adds more than 2 grey levels to
                      // the left pixel or to its match in the right view, else 0
  cv::Mat instrument;        // CV_8UC1, 255 where the left pixel shows an instrument, else 0
  cv::Mat right_instrument;  // CV_8UC1, the same for the right view
  cv::Mat low_texture;       // CV_8UC1, 255 where the left pixel shows a flat-texture patch
};

class SyntheticVideo {
 public:
  // Throws std::invalid_argument as validate_synth_options.
  explicit SyntheticVideo(const SynthOptions& options);

  // Frame t in [0, options.frames); throws std::out_of_range otherwise.
  SynthFrame render(int t) const;

  // Rectified geometry: focal length, baseline (mm) and Q as cv::stereoRectify would give it.
  StereoGeometry geometry() const;
  // The camera matrix shared by both views, 3x3 CV_64F.
  cv::Mat camera_matrix() const;

  const SynthOptions& options() const { return options_; }
  cv::Size image_size() const { return {options_.width, options_.height}; }
  // Factor (0, 1] by which the surface relief was flattened to rule out occlusions.
  double relief_scale() const;

 private:
  struct Scene;

  SynthOptions options_;
  double focal_px_;
  std::shared_ptr<const Scene> scene_;
};

// "frame_000012" for t = 12: the frame names of written synthetic videos.
std::string synth_frame_name(int t);

// The video as a StereoSequence named "synthetic" whose frames carry the disparity and flow
// ground truth; frames are rendered on read().
SequencePtr open_synthetic_sequence(const SynthOptions& options);

}  // namespace tistsl::stages
