// Per-frame and temporal disparity errors of the CODD protocol (Li et al., WACV 2023), the one the
// TiS-TSL paper reports, as ../fixtures/README.md (section `metrics/`) defines them.
//
// Units: disparity and flow in pixels, percentages in 0..100. A frame is CV_32FC1 disparity;
// ground truth is valid where min_disparity < g < max_disparity (so 0, NaN and inf are unknown).
// Values are taken as stored (float) and accumulated in double. Every function is stateless and
// thread-safe; SequenceEvaluator (sequence_evaluator.h) strings them together over a sequence.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

// The six reported numbers of a frame set, a sequence or a summary; NaN where undefined (no
// valid pixel or no valid frame pair).
struct MetricValues {
  double epe_px = kUndefined;             // mean |d - g| over valid pixels
  double bad3_pct = kUndefined;           // % of valid pixels with |d - g| > 3
  double tepe_px = kUndefined;            // temporal EPE
  double tepe_bad3_pct = kUndefined;      // % of temporal errors > 3
  double tepe_r = kUndefined;             // relative temporal EPE
  double tepe_r_bad100_pct = kUndefined;  // % of relative temporal errors > 1
};

// The JSON/CSV keys, in the order of MetricValues: EPE_px, bad3_pct, TEPE_px, TEPE_bad3_pct,
// TEPE_r, TEPE_r_bad100_pct.
const std::array<const char*, 6>& metric_keys();

// The value of key number `key` (0..5, as metric_keys()); throws std::out_of_range otherwise.
double metric_value(const MetricValues& values, std::size_t key);
double& metric_value(MetricValues& values, std::size_t key);

struct CoddOptions {
  float min_disparity = 1.0f;      // ground truth valid when min < g < max, px
  float max_disparity = 210.0f;    // px
  float max_flow = 210.0f;         // pixels whose flow magnitude is >= this are left out, px
  float bad_threshold = 3.0f;      // bad3: error > this, px
  double relative_epsilon = 1e-3;  // TEPE_r denominator |W(g_t) - g_{t-1}| + this, px
};

// Spatial errors of one frame; pixels = 0 (and NaN values) when no pixel is valid.
struct FrameErrors {
  double epe_px = kUndefined;
  double bad3_pct = kUndefined;
  std::size_t pixels = 0;  // valid ground-truth pixels
};

// Temporal errors of the frame pair (t-1, t); pixels = 0 (and NaN values) when the mask is empty.
struct PairErrors {
  double tepe_px = kUndefined;
  double tepe_bad3_pct = kUndefined;
  double tepe_r = kUndefined;
  double tepe_r_bad100_pct = kUndefined;
  std::size_t pixels = 0;  // pixels in the temporal mask
};

// EPE and bad-3 of one frame over the valid ground-truth pixels. Throws std::invalid_argument
// unless both are non-empty CV_32FC1 of one size, or when the prediction is not finite at a valid
// pixel (its position named).
FrameErrors codd_frame_errors(const cv::Mat& prediction, const cv::Mat& ground_truth,
                              const CoddOptions& options = {});

// Temporal errors of the pair (t-1, t). With W the nearest-pixel backward warp by the forward
// flow from t-1 to t (W(a)(x, y) = a(x', y'), (x', y') = (x + u, y + v) rounded half to even, as
// torch's grid_sample(nearest) rounds; zero outside the image; an empty flow is zero flow):
//   e = |(W(d_t) - d_{t-1}) - (W(g_t) - g_{t-1})|
// over the pixels valid in g_{t-1}, with (x', y') inside the image, g_t valid at (x', y') and at
// (x, y), and flow magnitude < max_flow. TEPE = mean e, TEPE_bad3 = % e > 3, TEPE_r = mean of
// e / (|W(g_t) - g_{t-1}| + relative_epsilon), TEPE_r_bad100 = % of those ratios > 1.
// Throws std::invalid_argument unless the four maps are CV_32FC1 of one size and the flow is
// empty or CV_32FC2 of that size, or when a prediction used is not finite.
PairErrors codd_pair_errors(const cv::Mat& prediction_prev, const cv::Mat& ground_truth_prev,
                            const cv::Mat& prediction, const cv::Mat& ground_truth,
                            const cv::Mat& flow_prev_to_current, const CoddOptions& options = {});

// The nearest-pixel backward warp W above of a CV_32FC1 map: result(x, y) = image(x', y'), 0 where
// (x', y') falls outside. Throws std::invalid_argument for other types or sizes.
cv::Mat warp_nearest(const cv::Mat& image, const cv::Mat& flow);

// CODD's ground-truth rule: valid when min_disparity < g < max_disparity (false for NaN, and for
// inf with a finite max). Shared with the confidence metrics so both count the same pixels.
inline bool valid_ground_truth(float g, float min_disparity, float max_disparity) {
  return g > min_disparity && g < max_disparity;
}

// Throws std::invalid_argument("NAME must be a non-empty CV_32FC1 map, got ...") otherwise.
void require_disparity_map(const cv::Mat& map, const std::string& name);
// Throws std::invalid_argument("NAME_A is ... but NAME_B is ...; they must have one size").
void require_same_size(const cv::Mat& a, const cv::Mat& b, const std::string& name_a,
                       const std::string& name_b);

}  // namespace tistsl::stages
