// An example stage plugin: a causal temporal median filter of disparity.
//
// Build it as a shared library against the project's headers (only OpenCV is linked; see
// CMakeLists.txt beside this file) and load it with `tistsl infer --plugin
// libtistsl_temporal_median.so --post temporal_median`. The library exports one function,
// tistsl_register_stages, which adds the stage to the registry it is given.
//
// The stage replaces each pixel's disparity by the median of its known (> 0) values over the
// current frame and the `temporal_median.window - 1` frames before it, which removes single-frame
// flicker. It keeps frames between calls, so it is kSerial: the graph hands it frames one at a
// time in order.
#include <algorithm>
#include <deque>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "pipeline/stage_registry.h"
#include "stages/stage.h"

namespace {

using tistsl::stages::Concurrency;
using tistsl::stages::FrameResult;

class TemporalMedian : public tistsl::stages::PostProcessStage {
 public:
  explicit TemporalMedian(long long window) : window_(window) {
    if (window < 1 || window > 15) {
      throw std::invalid_argument("temporal_median.window must be in 1..15 frames, got " +
                                  std::to_string(window));
    }
  }

  Concurrency concurrency() const override { return Concurrency::kSerial; }
  void begin(const tistsl::stages::SequenceInfo&) override { history_.clear(); }

  FrameResult process(const FrameResult& result) override {
    if (result.disparity.type() != CV_32FC1) {
      throw std::invalid_argument("temporal_median: frame '" + result.frame.name +
                                  "' has no CV_32FC1 disparity");
    }
    if (!history_.empty() && history_.front().size() != result.disparity.size()) {
      throw std::invalid_argument("temporal_median: frame '" + result.frame.name +
                                  "' changes the disparity size");
    }
    history_.push_back(result.disparity);
    if (history_.size() > static_cast<std::size_t>(window_)) history_.pop_front();
    FrameResult out = result;
    out.disparity = median_of_history();
    return out;
  }

 private:
  cv::Mat median_of_history() const {
    const cv::Mat& newest = history_.back();
    cv::Mat out(newest.size(), CV_32FC1);
    std::vector<float> values;
    values.reserve(history_.size());
    for (int y = 0; y < out.rows; ++y) {
      float* row = out.ptr<float>(y);
      for (int x = 0; x < out.cols; ++x) {
        values.clear();
        for (const cv::Mat& d : history_) {
          const float v = d.ptr<float>(y)[x];
          if (v > 0.0f) values.push_back(v);
        }
        row[x] = values.empty() ? 0.0f : median(values);
      }
    }
    return out;
  }

  // The middle value; for an even count, the mean of the two middle ones.
  static float median(std::vector<float>& values) {
    const std::size_t mid = values.size() / 2;
    std::nth_element(values.begin(), values.begin() + mid, values.end());
    if (values.size() % 2 == 1) return values[mid];
    const float upper = values[mid];
    const float lower = *std::max_element(values.begin(), values.begin() + mid);
    return 0.5f * (lower + upper);
  }

  long long window_;
  std::deque<cv::Mat> history_;
};

}  // namespace

TISTSL_PLUGIN_EXPORT void tistsl_register_stages(tistsl::StageRegistry& registry) {
  registry.add_post_process(
      "temporal_median",
      "plugin: causal per-pixel median of disparity over the last N frames "
      "(temporal_median.window)",
      [](const tistsl::stages::StageOptions& options) {
        return std::make_unique<TemporalMedian>(options.get_int("temporal_median.window", 3));
      });
}
