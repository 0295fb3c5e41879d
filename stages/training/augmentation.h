// IGEV-Stereo's training augmentation (the official core/utils/augmentor.py FlowAugmentor, as
// train_stereo.py configures it: no flips, y-jitter on), for labelled pairs and for the
// teacher-student clips of I2V and V2V.
//
// A draw (what to do) is separate from its application (doing it), so one draw can serve every
// frame of a clip and both the teacher's and the student's view:
//   - photometric: colour jitter (brightness, contrast, saturation, hue in a random order; left and
//     right jittered alike, or independently with probability 0.2) and the right-image eraser
//     (1 or 2 rectangles filled with the right image's mean colour, probability 0.5);
//   - spatial: resize by 2^U(-0.2, 0.4), stretched per axis with probability 0.8, never below
//     the crop + 8 px; a random crop, the right one shifted by -2..2 rows (y-jitter). Disparity is
//     resized with its validity and multiplied by the horizontal scale.
// Images are CV_8UC3 BGR; disparity CV_32FC1 px (0 = unknown); validity CV_32FC1 0 or 1.
// Stateless functions (the draws use the caller's TrainingRng); thread-safe for distinct inputs.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "stages/training/training_rng.h"
#include "stages/video/stereo_sequence.h"

namespace tistsl::stages {

struct AugmentOptions {
  int crop_height = 256;                // px, multiple of 32 (the network's stride)
  int crop_width = 320;                 // px, multiple of 32
  double min_scale_log2 = -0.2;         // resize factor 2^U(min, max) (IGEV --spatial_scale)
  double max_scale_log2 = 0.4;          //
  double stretch_probability = 0.8;     // chance of an extra per-axis factor 2^U(-s, s)
  double max_stretch_log2 = 0.2;        // s
  bool y_jitter = true;                 // right crop starts -2..2 rows off the left one
  bool photometric = true;              // false: no colour jitter and no eraser
  double brightness = 0.4;              // factor drawn in [1 - b, 1 + b]
  double contrast = 0.4;                // factor drawn in [1 - c, 1 + c]
  double saturation_min = 0.0;          // factor drawn in [min, max] (IGEV --saturation_range)
  double saturation_max = 1.4;          //
  double hue = 0.5 / 3.14;              // shift drawn in [-h, h], fraction of the hue circle
  double asymmetric_probability = 0.2;  // chance of jittering left and right independently
  double eraser_probability = 0.5;      // chance of erasing 1 or 2 rectangles of the right image
  int eraser_min = 50;                  // rectangle sides drawn in [min, max) px
  int eraser_max = 100;                 //
  // Clips: each student frame gets its own photometric draw (colour jitter and eraser) instead of
  // one for the whole clip. What one frame loses (an erased match, a colour shift) its neighbours
  // still show, so the temporal modes have something to carry over; the teacher's view stays
  // clean and the spatial draw stays shared.
  bool photometric_per_frame = false;
  // Clips: the teacher sees each frame whole (uncropped, unscaled, no y-jitter) instead of the
  // student's crop, and its prediction is cut to the crop afterwards (crop_prediction). On a
  // small crop the teacher cannot match the left band whose correspondences fall outside the
  // right crop, and it lacks the context around it, so its pseudo labels are worse there; whole
  // frames give it what inference gives it. Measured, it made I2V worse (data/weights/README.md,
  // "Sixth pilot"); off by default.
  bool full_frame_teacher = false;
};

// Throws std::invalid_argument naming the option and its rule.
void validate(const AugmentOptions& options);

// One colour jitter: factors 1 and hue 0 leave the image unchanged.
struct ColorJitterDraw {
  double brightness = 1.0;
  double contrast = 1.0;
  double saturation = 1.0;
  double hue = 0.0;                      // fraction of the hue circle
  std::array<int, 4> order{0, 1, 2, 3};  // 0 brightness, 1 contrast, 2 saturation, 3 hue
};

struct PhotometricDraw {
  bool asymmetric = false;       // left and right jittered independently (else as one image)
  ColorJitterDraw left;          //
  ColorJitterDraw right;         // equal to left unless asymmetric
  std::vector<cv::Rect> erased;  // right-image rectangles, input image coordinates
};

struct SpatialDraw {
  double scale_x = 1.0;  // horizontal resize factor
  double scale_y = 1.0;  // vertical resize factor
  int x0 = 0;            // crop origin in the resized image, px
  int y0 = 0;            //
  int right_dy = 0;      // extra rows of the right crop (y-jitter), px
};

PhotometricDraw draw_photometric(TrainingRng& rng, cv::Size image, const AugmentOptions& options);
SpatialDraw draw_spatial(TrainingRng& rng, cv::Size image, const AugmentOptions& options);

// The colour jitter of one BGR image, the operations in draw.order.
cv::Mat apply_color_jitter(const cv::Mat& bgr, const ColorJitterDraw& draw);
// Colour jitter of both images (symmetric: as one stacked image), then the eraser on the right.
void apply_photometric(cv::Mat& left, cv::Mat& right, const PhotometricDraw& draw);

// The crop of one view: resized by the draw and cut at (x0, y0 + dy), crop_width x crop_height.
cv::Mat crop_image(const cv::Mat& image, const SpatialDraw& draw, const AugmentOptions& options,
                   int dy = 0);
// The same crop of a disparity map (0 = unknown): a pixel is valid only where every source pixel
// that the bilinear resize mixes is valid; values are multiplied by scale_x.
void crop_disparity(const cv::Mat& disparity, const SpatialDraw& draw,
                    const AugmentOptions& options, cv::Mat& cropped, cv::Mat& valid);

// A labelled frame for supervised training (the student's view).
struct TrainingPair {
  cv::Mat left;       // CV_8UC3, crop size
  cv::Mat right;      //
  cv::Mat disparity;  // CV_32FC1 px, 0 where not valid
  cv::Mat valid;      // CV_32FC1, 1 = ground truth known
};

// The frames of a clip as the teacher sees them (the clean crop, or with full_frame_teacher the
// clean whole frame) and as the student sees them (the crop after the photometric augmentation),
// in time order, with the ground truth of the crop where a frame has one (disparity and valid as
// in TrainingPair; all zero where it has none).
struct TrainingClip {
  std::vector<cv::Mat> teacher_left;
  std::vector<cv::Mat> teacher_right;
  bool full_frame_teacher = false;  // teacher_* are whole frames; `spatial` makes the crop
  SpatialDraw spatial;              // the clip's crop
  std::vector<cv::Mat> student_left;
  std::vector<cv::Mat> student_right;
  std::vector<cv::Mat> disparity;
  std::vector<cv::Mat> valid;
};

// IGEV's augmentation of one labelled frame: photometric, then spatial. Throws
// std::invalid_argument when the frame has no ground truth.
TrainingPair augment_pair(const StereoFrame& frame, TrainingRng& rng,
                          const AugmentOptions& options);

// One photometric (or, with photometric_per_frame, one per frame) and one spatial draw for the
// whole clip, so the student's clip stays a
// coherent video. Throws std::invalid_argument for an empty clip or frames of different sizes.
TrainingClip augment_clip(const std::vector<StereoFrame>& frames, TrainingRng& rng,
                          const AugmentOptions& options);

}  // namespace tistsl::stages
