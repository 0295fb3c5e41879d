#include "stages/post/writers.h"

#include <cmath>
#include <filesystem>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "stages/geometry/depth.h"
#include "stages/io/binary_file.h"
#include "stages/io/disparity_color.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "stages/video/video_sequence.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

namespace {

// A per-frame writer: one file per frame in `folder`, written by `write`.
class FrameWriter : public SinkStage {
 public:
  using Write = void (*)(const std::string& stem, const FrameResult& result,
                         const SequenceInfo& sequence, bool option);
  FrameWriter(fs::path folder, Write write, bool option = false)
      : folder_(std::move(folder)), write_(write), option_(option) {}
  Concurrency concurrency() const override { return Concurrency::kParallel; }
  void begin(const SequenceInfo& sequence) override {
    sequence_ = sequence;
    fs::create_directories(folder_);
  }
  void consume(const FrameResult& result) override {
    write_((folder_ / output_name(result.frame)).string(), result, sequence_, option_);
  }

 private:
  fs::path folder_;
  Write write_;
  bool option_;
  SequenceInfo sequence_;
};

void write_disparity(const std::string& stem, const FrameResult& r, const SequenceInfo&,
                     bool png16) {
  write_pfm(stem + ".pfm", r.disparity);
  if (png16) write_png16_disparity(stem + ".png", r.disparity);
}

void write_depth(const std::string& stem, const FrameResult& r, const SequenceInfo&, bool) {
  if (!r.depth.empty()) write_pfm(stem + ".pfm", r.depth);
}

void write_confidence(const std::string& stem, const FrameResult& r, const SequenceInfo&, bool) {
  if (r.confidence.empty()) return;
  cv::Mat scaled;
  r.confidence.convertTo(scaled, CV_16UC1, 65535.0);
  encode_image_file_atomic(stem + ".png", "PNG", ".png", scaled);
}

void write_vis(const std::string& stem, const FrameResult& r, const SequenceInfo&, bool) {
  if (!r.vis.empty()) write_png_atomic(stem + ".png", r.vis);
}

void write_cloud(const std::string& stem, const FrameResult& r, const SequenceInfo& sequence,
                 bool) {
  if (!sequence.geometry) return;
  write_point_cloud(stem + ".ply", r.disparity, r.frame.left, sequence.geometry->Q,
                    r.confidence.empty() ? nullptr : &r.confidence);
}

class VideoWriter : public SinkStage {
 public:
  VideoWriter(const std::string& out_dir, double fps)
      : folder_(fs::path(out_dir) / "vis"), fps_(fps) {
    if (!std::isfinite(fps) || fps <= 0.0) {
      throw std::invalid_argument("video fps must be finite and > 0, got " + std::to_string(fps));
    }
  }
  ~VideoWriter() override { discard(); }
  Concurrency concurrency() const override { return Concurrency::kSerial; }
  void begin(const SequenceInfo&) override {
    discard();
    fs::create_directories(folder_);
  }
  void consume(const FrameResult& result) override {
    if (result.vis.empty()) return;
    if (!writer_.isOpened()) open(result.vis.size());
    if (result.vis.size() != size_) {
      throw std::runtime_error("video '" + final_path() + "': picture of frame '" +
                               output_name(result.frame) + "' changes size");
    }
    writer_.write(result.vis);
  }
  void finish() override {
    if (!writer_.isOpened()) return;
    writer_.release();
    fs::rename(partial_path(), final_path());
  }

 private:
  std::string partial_path() const { return (folder_ / ".video.partial.mp4").string(); }
  std::string final_path() const { return (folder_ / "video.mp4").string(); }
  void open(cv::Size size) {
    size_ = size;
    writer_.open(partial_path(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps_, size);
    if (!writer_.isOpened()) {
      throw std::runtime_error("video '" + final_path() + "': the MPEG-4 encoder cannot open it");
    }
  }
  void discard() {
    if (!writer_.isOpened()) return;
    writer_.release();
    std::error_code ignored;
    fs::remove(partial_path(), ignored);
  }

  fs::path folder_;
  double fps_;
  cv::Size size_;
  cv::VideoWriter writer_;
};

}  // namespace

std::string output_name(const StereoFrame& frame) {
  return frame.name.empty() ? video_frame_name(frame.index) : frame.name;
}

std::unique_ptr<SinkStage> create_disparity_writer(const std::string& out_dir, bool png16) {
  return std::make_unique<FrameWriter>(fs::path(out_dir) / "disparity", write_disparity, png16);
}

std::unique_ptr<SinkStage> create_depth_writer(const std::string& out_dir) {
  return std::make_unique<FrameWriter>(fs::path(out_dir) / "depth", write_depth);
}

std::unique_ptr<SinkStage> create_confidence_writer(const std::string& out_dir) {
  return std::make_unique<FrameWriter>(fs::path(out_dir) / "confidence", write_confidence);
}

std::unique_ptr<SinkStage> create_vis_writer(const std::string& out_dir) {
  return std::make_unique<FrameWriter>(fs::path(out_dir) / "vis", write_vis);
}

std::unique_ptr<SinkStage> create_point_cloud_writer(const std::string& out_dir) {
  return std::make_unique<FrameWriter>(fs::path(out_dir) / "pointcloud", write_cloud);
}

std::unique_ptr<SinkStage> create_video_writer(const std::string& out_dir, double fps) {
  return std::make_unique<VideoWriter>(out_dir, fps);
}

}  // namespace tistsl::stages
