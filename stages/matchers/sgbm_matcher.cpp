#include "stages/matchers/sgbm_matcher.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>

namespace tistsl::stages {

namespace {

int sgbm_mode(const std::string& name) {
  if (name == "sgbm") return cv::StereoSGBM::MODE_SGBM;
  if (name == "hh") return cv::StereoSGBM::MODE_HH;
  if (name == "3way") return cv::StereoSGBM::MODE_SGBM_3WAY;
  throw std::invalid_argument("SGBM mode must be sgbm, hh or 3way, got '" + name + "'");
}

cv::Ptr<cv::StereoSGBM> make_sgbm(const SgbmOptions& o, int channels) {
  const int area = channels * o.block_size * o.block_size;
  return cv::StereoSGBM::create(o.min_disparity, o.num_disparities, o.block_size, 8 * area,
                                32 * area, /*disp12MaxDiff=*/-1, /*preFilterCap=*/63, o.uniqueness,
                                o.speckle_window, o.speckle_range, sgbm_mode(o.mode));
}

// CV_16S fixed point (1/16 px) -> CV_32FC1 px; no match and non-positive disparities -> 0.
cv::Mat to_pixels(const cv::Mat& fixed, int min_disparity) {
  cv::Mat out(fixed.size(), CV_32FC1);
  for (int y = 0; y < fixed.rows; ++y) {
    const short* in = fixed.ptr<short>(y);
    float* row = out.ptr<float>(y);
    for (int x = 0; x < fixed.cols; ++x) {
      const float d = in[x] / 16.0f;
      row[x] = (in[x] < min_disparity * 16 || d <= 0.0f) ? 0.0f : d;
    }
  }
  return out;
}

// SGBM leaves the first min_disparity + num_disparities columns without a match; padding both
// images on the left with black by that much lets every real column search its full range
// (candidates in the padding cost more than real texture and lose).
cv::Mat padded_disparity(const cv::Mat& left, const cv::Mat& right, const SgbmOptions& o) {
  const int pad = o.min_disparity + o.num_disparities;
  cv::Mat left_padded, right_padded, fixed;
  cv::copyMakeBorder(left, left_padded, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::copyMakeBorder(right, right_padded, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  make_sgbm(o, left.channels())->compute(left_padded, right_padded, fixed);
  return to_pixels(fixed.colRange(pad, pad + left.cols), o.min_disparity);
}

// The right view's disparity (right x matches left x + d): SGBM on the mirrored pair.
cv::Mat right_disparity(const cv::Mat& left, const cv::Mat& right, const SgbmOptions& o) {
  cv::Mat left_mirror, right_mirror;
  cv::flip(left, left_mirror, 1);
  cv::flip(right, right_mirror, 1);
  cv::Mat pixels = padded_disparity(right_mirror, left_mirror, o);
  cv::flip(pixels, pixels, 1);
  return pixels;
}

// Keeps left disparities whose match in the right view points back within the tolerance.
void left_right_check(cv::Mat& left_disp, const cv::Mat& right_disp, double tolerance) {
  for (int y = 0; y < left_disp.rows; ++y) {
    float* row = left_disp.ptr<float>(y);
    const float* other = right_disp.ptr<float>(y);
    for (int x = 0; x < left_disp.cols; ++x) {
      if (row[x] <= 0.0f) continue;
      const int xr = static_cast<int>(std::lround(x - row[x]));
      if (xr < 0 || other[xr] <= 0.0f || std::abs(other[xr] - row[x]) > tolerance) row[x] = 0.0f;
    }
  }
}

class SgbmMatcher : public MatcherStage {
 public:
  explicit SgbmMatcher(const SgbmOptions& options) : options_(options) { validate(options_); }
  Concurrency concurrency() const override { return Concurrency::kParallel; }
  cv::Mat process(const StereoFrame& frame) override {
    return sgbm_disparity(frame.left, frame.right, options_);
  }
  std::string summary() const override {
    return "OpenCV StereoSGBM (" + options_.mode + ", disparities " +
           std::to_string(options_.min_disparity) + ".." +
           std::to_string(options_.min_disparity + options_.num_disparities) + " px, block " +
           std::to_string(options_.block_size) +
           (options_.left_right_check ? ", left-right check)" : ")");
  }

 private:
  SgbmOptions options_;
};

}  // namespace

void validate(const SgbmOptions& o) {
  if (o.num_disparities <= 0 || o.num_disparities % 16 != 0) {
    throw std::invalid_argument("SGBM num_disparities must be positive and divisible by 16, got " +
                                std::to_string(o.num_disparities));
  }
  if (o.block_size < 1 || o.block_size % 2 == 0) {
    throw std::invalid_argument("SGBM block_size must be odd and >= 1, got " +
                                std::to_string(o.block_size));
  }
  if (o.min_disparity < 0) {
    throw std::invalid_argument("SGBM min_disparity must be >= 0, got " +
                                std::to_string(o.min_disparity));
  }
  if (o.uniqueness < 0 || o.speckle_window < 0 || o.speckle_range < 0) {
    throw std::invalid_argument("SGBM uniqueness, speckle_window and speckle_range must be >= 0");
  }
  if (!(o.left_right_tolerance >= 0.0) || !std::isfinite(o.left_right_tolerance)) {
    throw std::invalid_argument("SGBM lr_tolerance must be finite and >= 0 px, got " +
                                std::to_string(o.left_right_tolerance));
  }
  sgbm_mode(o.mode);
}

SgbmOptions sgbm_options_from(const StageOptions& s) {
  SgbmOptions o;
  o.min_disparity = static_cast<int>(s.get_int("sgbm.min_disparity", o.min_disparity));
  o.num_disparities = static_cast<int>(s.get_int("sgbm.num_disparities", o.num_disparities));
  o.block_size = static_cast<int>(s.get_int("sgbm.block_size", o.block_size));
  o.uniqueness = static_cast<int>(s.get_int("sgbm.uniqueness", o.uniqueness));
  o.speckle_window = static_cast<int>(s.get_int("sgbm.speckle_window", o.speckle_window));
  o.speckle_range = static_cast<int>(s.get_int("sgbm.speckle_range", o.speckle_range));
  o.left_right_check = s.get_bool("sgbm.lr_check", o.left_right_check);
  o.left_right_tolerance = s.get_double("sgbm.lr_tolerance", o.left_right_tolerance);
  o.mode = s.get("sgbm.mode", o.mode);
  validate(o);
  return o;
}

cv::Mat sgbm_disparity(const cv::Mat& left, const cv::Mat& right, const SgbmOptions& options) {
  if (left.empty() || left.size() != right.size() || left.type() != right.type() ||
      (left.type() != CV_8UC3 && left.type() != CV_8UC1)) {
    throw std::invalid_argument("SGBM needs a non-empty 8-bit pair of one size and type, got " +
                                std::to_string(left.cols) + "x" + std::to_string(left.rows) +
                                " and " + std::to_string(right.cols) + "x" +
                                std::to_string(right.rows));
  }
  validate(options);
  cv::Mat disparity = padded_disparity(left, right, options);
  if (options.left_right_check) {
    left_right_check(disparity, right_disparity(left, right, options),
                     options.left_right_tolerance);
  }
  return disparity;
}

std::unique_ptr<MatcherStage> create_sgbm_matcher(const SgbmOptions& options) {
  return std::make_unique<SgbmMatcher>(options);
}

}  // namespace tistsl::stages
