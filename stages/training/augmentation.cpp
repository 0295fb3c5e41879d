#include "stages/training/augmentation.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

namespace {

void require(bool ok, const std::string& rule) {
  if (!ok) throw std::invalid_argument("augmentation option " + rule);
}

bool is_probability(double p) { return std::isfinite(p) && p >= 0.0 && p <= 1.0; }

ColorJitterDraw draw_jitter(TrainingRng& rng, const AugmentOptions& options) {
  ColorJitterDraw draw;
  const std::vector<int> order = rng.permutation(4);
  std::copy(order.begin(), order.end(), draw.order.begin());
  draw.brightness = rng.uniform(std::max(0.0, 1.0 - options.brightness), 1.0 + options.brightness);
  draw.contrast = rng.uniform(std::max(0.0, 1.0 - options.contrast), 1.0 + options.contrast);
  draw.saturation = rng.uniform(options.saturation_min, options.saturation_max);
  draw.hue = rng.uniform(-options.hue, options.hue);
  return draw;
}

// 3-channel luminance of a CV_32FC3 BGR image (ITU-R 601, as torchvision's rgb_to_grayscale).
cv::Mat luminance(const cv::Mat& bgr) {
  cv::Mat gray;
  cv::transform(bgr, gray, cv::Matx13f(0.114f, 0.587f, 0.299f));
  cv::Mat three;
  cv::merge(std::vector<cv::Mat>{gray, gray, gray}, three);
  return three;
}

void clamp_to_byte_range(cv::Mat& image) {
  cv::max(image, 0.0, image);
  cv::min(image, 255.0, image);
}

// factor * image + (1 - factor) * other, clamped to 0..255.
void blend(cv::Mat& image, const cv::Mat& other, double factor) {
  cv::addWeighted(image, factor, other, 1.0 - factor, 0.0, image);
  clamp_to_byte_range(image);
}

void shift_hue(cv::Mat& image, double shift) {
  cv::Mat hsv = image / 255.0;
  cv::cvtColor(hsv, hsv, cv::COLOR_BGR2HSV);  // float: H in degrees [0, 360)
  std::vector<cv::Mat> channels;
  cv::split(hsv, channels);
  channels[0].forEach<float>([shift](float& h, const int*) {
    h = static_cast<float>(std::fmod(h + shift * 360.0 + 720.0, 360.0));
  });
  cv::merge(channels, hsv);
  cv::cvtColor(hsv, image, cv::COLOR_HSV2BGR);
  image *= 255.0;
  clamp_to_byte_range(image);
}

// The affine map of the crop as a destination -> source matrix (pixel centres, as cv::resize).
cv::Matx23d crop_map(const SpatialDraw& draw, int dy) {
  return {1.0 / draw.scale_x,
          0.0,
          (draw.x0 + 0.5) / draw.scale_x - 0.5,
          0.0,
          1.0 / draw.scale_y,
          (draw.y0 + dy + 0.5) / draw.scale_y - 0.5};
}

cv::Mat warp(const cv::Mat& image, const SpatialDraw& draw, const AugmentOptions& options, int dy) {
  cv::Mat out;
  cv::warpAffine(image, out, crop_map(draw, dy), {options.crop_width, options.crop_height},
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace

void validate(const AugmentOptions& o) {
  require(o.crop_height >= 32 && o.crop_height % 32 == 0 && o.crop_width >= 32 &&
              o.crop_width % 32 == 0,
          "crop must be positive multiples of 32 px, got " + std::to_string(o.crop_height) + "x" +
              std::to_string(o.crop_width));
  require(std::isfinite(o.min_scale_log2) && std::isfinite(o.max_scale_log2) &&
              o.min_scale_log2 <= o.max_scale_log2,
          "scale range must be finite with min <= max");
  require(is_probability(o.stretch_probability) && is_probability(o.asymmetric_probability) &&
              is_probability(o.eraser_probability),
          "probabilities must be in [0, 1]");
  require(std::isfinite(o.max_stretch_log2) && o.max_stretch_log2 >= 0, "stretch must be >= 0");
  require(o.brightness >= 0 && o.contrast >= 0 && o.hue >= 0 && o.hue <= 0.5,
          "brightness and contrast must be >= 0 and hue in [0, 0.5]");
  require(o.saturation_min >= 0 && o.saturation_min <= o.saturation_max,
          "saturation range must have 0 <= min <= max");
  require(o.eraser_min >= 1 && o.eraser_min < o.eraser_max,
          "eraser sides must have 1 <= min < max");
}

PhotometricDraw draw_photometric(TrainingRng& rng, cv::Size image, const AugmentOptions& options) {
  PhotometricDraw draw;
  if (!options.photometric) return draw;
  draw.asymmetric = rng.chance(options.asymmetric_probability);
  draw.left = draw_jitter(rng, options);
  draw.right = draw.asymmetric ? draw_jitter(rng, options) : draw.left;
  if (rng.chance(options.eraser_probability)) {
    const int64_t count = rng.integer(1, 3);
    for (int64_t i = 0; i < count; ++i) {
      const int x = static_cast<int>(rng.integer(0, image.width));
      const int y = static_cast<int>(rng.integer(0, image.height));
      const int w = static_cast<int>(rng.integer(options.eraser_min, options.eraser_max));
      const int h = static_cast<int>(rng.integer(options.eraser_min, options.eraser_max));
      draw.erased.push_back(cv::Rect(x, y, w, h) & cv::Rect({0, 0}, image));
    }
  }
  return draw;
}

SpatialDraw draw_spatial(TrainingRng& rng, cv::Size image, const AugmentOptions& options) {
  // Never smaller than the crop plus the margin that the y-jitter needs.
  const double min_scale = std::max((options.crop_height + 8.0) / image.height,
                                    (options.crop_width + 8.0) / image.width);
  SpatialDraw draw;
  const double scale = std::exp2(rng.uniform(options.min_scale_log2, options.max_scale_log2));
  draw.scale_x = scale;
  draw.scale_y = scale;
  if (rng.chance(options.stretch_probability)) {
    draw.scale_x *= std::exp2(rng.uniform(-options.max_stretch_log2, options.max_stretch_log2));
    draw.scale_y *= std::exp2(rng.uniform(-options.max_stretch_log2, options.max_stretch_log2));
  }
  draw.scale_x = std::max(draw.scale_x, min_scale);
  draw.scale_y = std::max(draw.scale_y, min_scale);
  const int width = static_cast<int>(std::lround(image.width * draw.scale_x));
  const int height = static_cast<int>(std::lround(image.height * draw.scale_y));
  if (options.y_jitter) {
    draw.y0 = static_cast<int>(rng.integer(2, height - options.crop_height - 2));
    draw.x0 = static_cast<int>(rng.integer(2, width - options.crop_width - 2));
    draw.right_dy = static_cast<int>(rng.integer(-2, 3));
  } else {
    draw.y0 = static_cast<int>(rng.integer(0, height - options.crop_height));
    draw.x0 = static_cast<int>(rng.integer(0, width - options.crop_width));
  }
  return draw;
}

cv::Mat apply_color_jitter(const cv::Mat& bgr, const ColorJitterDraw& draw) {
  cv::Mat image;
  bgr.convertTo(image, CV_32FC3);
  for (const int op : draw.order) {
    if (op == 0) {
      blend(image, cv::Mat::zeros(image.size(), image.type()), draw.brightness);
    } else if (op == 1) {
      const double mean = cv::mean(luminance(image))[0];
      blend(image, cv::Mat(image.size(), image.type(), cv::Scalar::all(mean)), draw.contrast);
    } else if (op == 2) {
      blend(image, luminance(image), draw.saturation);
    } else {
      shift_hue(image, draw.hue);
    }
  }
  cv::Mat out;
  image.convertTo(out, CV_8UC3);  // rounds and saturates
  return out;
}

void apply_photometric(cv::Mat& left, cv::Mat& right, const PhotometricDraw& draw) {
  if (draw.asymmetric) {
    left = apply_color_jitter(left, draw.left);
    right = apply_color_jitter(right, draw.right);
  } else {
    cv::Mat stacked;
    cv::vconcat(left, right, stacked);  // one image, as the official code jitters the pair
    stacked = apply_color_jitter(stacked, draw.left);
    left = stacked.rowRange(0, left.rows).clone();
    right = stacked.rowRange(left.rows, stacked.rows).clone();
  }
  if (draw.erased.empty()) return;
  const cv::Scalar mean_colour = cv::mean(right);
  for (const cv::Rect& rect : draw.erased) right(rect).setTo(mean_colour);
}

cv::Mat crop_image(const cv::Mat& image, const SpatialDraw& draw, const AugmentOptions& options,
                   int dy) {
  return warp(image, draw, options, dy);
}

void crop_disparity(const cv::Mat& disparity, const SpatialDraw& draw,
                    const AugmentOptions& options, cv::Mat& cropped, cv::Mat& valid) {
  cv::Mat known = cv::Mat::zeros(disparity.size(), CV_32FC1);
  known.setTo(1.0f, disparity > 0);
  const cv::Mat known_disparity = disparity.mul(known);  // NaN-free: ground truth holds no NaN
  const cv::Mat weight = warp(known, draw, options, 0);
  const cv::Mat sum = warp(known_disparity, draw, options, 0);
  valid = cv::Mat::zeros(weight.size(), CV_32FC1);
  valid.setTo(1.0f, weight > 0.999f);
  cropped = cv::Mat::zeros(weight.size(), CV_32FC1);
  cv::Mat scaled = sum * draw.scale_x;
  scaled.copyTo(cropped, valid > 0.5f);
}

TrainingPair augment_pair(const StereoFrame& frame, TrainingRng& rng,
                          const AugmentOptions& options) {
  if (frame.disparity.empty()) {
    throw std::invalid_argument("frame '" + frame.name + "' of '" + frame.sequence +
                                "' has no ground truth for supervised training");
  }
  const PhotometricDraw photometric = draw_photometric(rng, frame.left.size(), options);
  const SpatialDraw spatial = draw_spatial(rng, frame.left.size(), options);
  cv::Mat left = frame.left.clone();
  cv::Mat right = frame.right.clone();
  apply_photometric(left, right, photometric);
  TrainingPair pair;
  pair.left = crop_image(left, spatial, options);
  pair.right = crop_image(right, spatial, options, spatial.right_dy);
  crop_disparity(frame.disparity, spatial, options, pair.disparity, pair.valid);
  return pair;
}

TrainingClip augment_clip(const std::vector<StereoFrame>& frames, TrainingRng& rng,
                          const AugmentOptions& options) {
  if (frames.empty()) throw std::invalid_argument("a training clip needs at least one frame");
  const cv::Size size = frames.front().left.size();
  for (const StereoFrame& frame : frames) {
    if (frame.left.size() != size || frame.right.size() != size) {
      throw std::invalid_argument("clip of '" + frame.sequence + "': frame '" + frame.name +
                                  "' differs in size from the clip's first frame");
    }
  }
  std::vector<PhotometricDraw> photometric{draw_photometric(rng, size, options)};
  const SpatialDraw spatial = draw_spatial(rng, size, options);
  // Drawn after the spatial draw, so that per-clip runs keep their random sequence.
  while (options.photometric_per_frame && photometric.size() < frames.size()) {
    photometric.push_back(draw_photometric(rng, size, options));
  }
  TrainingClip clip;
  clip.full_frame_teacher = options.full_frame_teacher;
  clip.spatial = spatial;
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const StereoFrame& frame = frames[t];
    if (options.full_frame_teacher) {
      clip.teacher_left.push_back(frame.left.clone());
      clip.teacher_right.push_back(frame.right.clone());
    } else {
      clip.teacher_left.push_back(crop_image(frame.left, spatial, options));
      clip.teacher_right.push_back(crop_image(frame.right, spatial, options, spatial.right_dy));
    }
    cv::Mat left = frame.left.clone();
    cv::Mat right = frame.right.clone();
    apply_photometric(left, right, photometric[std::min(t, photometric.size() - 1)]);
    clip.student_left.push_back(crop_image(left, spatial, options));
    clip.student_right.push_back(crop_image(right, spatial, options, spatial.right_dy));
    cv::Mat disparity, valid;
    if (frame.disparity.empty()) {
      disparity = cv::Mat::zeros(clip.student_left.back().size(), CV_32FC1);
      valid = disparity.clone();
    } else {
      crop_disparity(frame.disparity, spatial, options, disparity, valid);
    }
    clip.disparity.push_back(disparity);
    clip.valid.push_back(valid);
  }
  return clip;
}

}  // namespace tistsl::stages
