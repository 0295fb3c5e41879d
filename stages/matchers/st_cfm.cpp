#include "stages/matchers/st_cfm.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

namespace {

bool known(float d) { return std::isfinite(d) && d > 0.0f; }

}  // namespace

void validate(const StCfmOptions& options) {
  if (!std::isfinite(options.eps) || options.eps <= 0.0) {
    throw std::invalid_argument("ST-CFM eps must be finite and > 0, got " +
                                std::to_string(options.eps));
  }
  if (!std::isfinite(options.tau) || options.tau < 0.0) {
    throw std::invalid_argument("ST-CFM tau must be finite and >= 0 px, got " +
                                std::to_string(options.tau));
  }
}

StCfmOptions st_cfm_options_from(const StageOptions& s) {
  StCfmOptions options;
  options.eps = s.get_double("stcfm.eps", options.eps);
  options.tau = s.get_double("stcfm.tau", options.tau);
  validate(options);
  return options;
}

cv::Mat st_cfm_confidence(const cv::Mat& forward, const cv::Mat& backward,
                          const StCfmOptions& options) {
  if (forward.type() != CV_32FC1 || backward.type() != CV_32FC1 || forward.empty() ||
      forward.size() != backward.size()) {
    throw std::invalid_argument(
        "ST-CFM needs two non-empty CV_32FC1 disparity maps of one size, got " +
        std::to_string(forward.cols) + "x" + std::to_string(forward.rows) + " and " +
        std::to_string(backward.cols) + "x" + std::to_string(backward.rows));
  }
  validate(options);
  cv::Mat weight(forward.size(), CV_32FC1);
  for (int y = 0; y < forward.rows; ++y) {
    const float* f = forward.ptr<float>(y);
    const float* b = backward.ptr<float>(y);
    float* w = weight.ptr<float>(y);
    for (int x = 0; x < forward.cols; ++x) {
      if (!known(f[x]) || !known(b[x])) {
        w[x] = 0.0f;
        continue;
      }
      // exp overflows to inf for large disagreements, which correctly gives W = 0.
      const double e = std::exp(options.eps * (std::abs(double{f[x]} - b[x]) - options.tau));
      w[x] = static_cast<float>(1.0 / (1.0 + e));
    }
  }
  return weight;
}

}  // namespace tistsl::stages
