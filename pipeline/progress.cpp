#include "pipeline/progress.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

namespace tistsl::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

class ProgressSink : public stages::SinkStage {
 public:
  ProgressSink(std::ostream& out, bool terminal) : out_(out), terminal_(terminal) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kSerial; }
  void begin(const stages::SequenceInfo& sequence) override {
    total_ = sequence.frames;
    done_ = 0;
    start_ = Clock::now();
  }
  void consume(const stages::FrameResult&) override {
    ++done_;
    const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    const double fps = seconds > 0.0 ? done_ / seconds : 0.0;
    const double eta = fps > 0.0 ? (total_ - done_) / fps : 0.0;
    std::ostringstream rates;
    rates << std::fixed << std::setprecision(2) << fps << " fps, ETA " << std::setprecision(0)
          << eta << " s";
    if (terminal_) {
      const std::size_t width = 30;
      const std::size_t filled = total_ > 0 ? width * done_ / total_ : width;
      out_ << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ') << "] " << done_
           << "/" << total_ << " frames " << rates.str() << std::flush;
      return;
    }
    const std::size_t every = std::max<std::size_t>(1, total_ / 10);
    if (done_ % every == 0 || done_ == total_) {
      out_ << "frame " << done_ << "/" << total_ << ", " << rates.str() << std::endl;
    }
  }
  void finish() override {
    if (terminal_) out_ << "\n" << std::flush;
  }

 private:
  std::ostream& out_;
  bool terminal_;
  std::size_t total_ = 0;
  std::size_t done_ = 0;
  Clock::time_point start_;
};

}  // namespace

std::unique_ptr<stages::SinkStage> create_progress_sink(std::ostream& out, bool terminal) {
  return std::make_unique<ProgressSink>(out, terminal);
}

}  // namespace tistsl::pipeline
