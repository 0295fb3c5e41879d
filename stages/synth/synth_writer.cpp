#include "stages/synth/synth_writer.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "stages/geometry/calibration.h"
#include "stages/io/binary_file.h"
#include "stages/io/flo.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "stages/synth/synthetic_video.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& dir, const std::string& rule) {
  throw std::runtime_error("synthetic video '" + dir.string() + "': " + rule);
}

// A sibling of `target` unique per process and call, so the final rename stays on one file system.
fs::path sibling(const fs::path& target, const std::string& kind) {
  static std::atomic<int> counter{0};
  return target.parent_path() / (target.filename().string() + "." + kind + "-" +
                                 std::to_string(::getpid()) + "-" + std::to_string(counter++));
}

// DIR itself, with "a/b/" and "a/./b" spelled "a/b".
fs::path normalised(const std::string& dir) {
  fs::path path = fs::path(dir).lexically_normal();
  if (path.filename().empty()) path = path.parent_path();
  if (path.empty()) fail(dir, "the directory name is empty");
  if (path.filename() == "." || path.filename() == "..") fail(dir, "name the directory itself");
  return path;
}

void make_directory(const fs::path& path, const fs::path& target) {
  std::error_code error;
  fs::create_directories(path, error);
  if (error) fail(target, "cannot create '" + path.string() + "': " + error.message());
}

void check_target(const fs::path& target, bool force) {
  std::error_code error;
  if (!fs::exists(target, error)) return;
  if (!fs::is_directory(target, error)) fail(target, "exists and is not a directory");
  if (!force && !fs::is_empty(target, error)) {
    fail(target, "directory exists and is not empty (use --force to replace it)");
  }
}

nlohmann::json options_json(const SynthOptions& o, const SyntheticVideo& video) {
  nlohmann::json names = nlohmann::json::array();
  nlohmann::json labelled = nlohmann::json::array();
  for (int t = 0; t < o.frames; ++t) {
    names.push_back(synth_frame_name(t));
    if (synth_frame_labelled(o, t)) labelled.push_back(synth_frame_name(t));
  }
  return {{"generator", "tistsl synth"},
          {"width_px", o.width},
          {"height_px", o.height},
          {"frames", o.frames},
          {"seed", o.seed},
          {"baseline_mm", o.baseline_mm},
          {"focal_px_option", o.focal_px},
          {"focal_px", video.geometry().focal_px},
          {"fov_deg", o.fov_deg},
          {"min_depth_mm", o.min_depth_mm},
          {"max_depth_mm", o.max_depth_mm},
          {"camera_speed_mm_per_frame", o.camera_speed_mm},
          {"camera_rotation_deg_per_frame", o.camera_rotation_deg},
          {"deformation_mm", o.deformation_mm},
          {"deformation_period_frames", o.deformation_period},
          {"highlight_strength", o.highlight_strength},
          {"low_texture_fraction", o.low_texture_fraction},
          {"palette", o.palette},
          {"lighting", o.lighting},
          {"light_motion_mm", o.light_motion_mm},
          {"vignetting", o.vignetting},
          {"noise_sigma_grey", o.noise_sigma},
          {"shot_noise", o.shot_noise},
          {"exposure", o.exposure},
          {"exposure_flicker", o.exposure_flicker},
          {"white_balance_flicker", o.white_balance_flicker},
          {"instruments", o.instruments},
          {"instrument_radius_mm", o.instrument_radius_mm},
          {"instrument_reflectance", o.instrument_reflectance},
          {"smoke_density", o.smoke_density},
          {"motion_blur", o.motion_blur},
          {"blur_samples", o.blur_samples},
          {"label_every", o.label_every},
          {"label_first", o.label_first},
          {"labelled_frames", labelled},
          {"relief_scale", video.relief_scale()},
          {"occlusions",
           "instruments only (occluded tissue keeps its disparity); disparity 0 where the match "
           "falls outside the right image"},
          {"frame_names", names}};
}

void write_calibration_file(const fs::path& path, const SyntheticVideo& video) {
  StereoCalibration calibration;
  calibration.K1 = video.camera_matrix();
  calibration.K2 = video.camera_matrix();
  calibration.D1 = cv::Mat::zeros(1, 5, CV_64F);
  calibration.D2 = cv::Mat::zeros(1, 5, CV_64F);
  calibration.R = cv::Mat::eye(3, 3, CV_64F);
  calibration.T = (cv::Mat_<double>(3, 1) << -video.options().baseline_mm, 0.0, 0.0);
  calibration.image_size = video.image_size();
  write_calibration(path.string(), calibration);
}

// Flow only with every frame labelled: a sparsely labelled video is a training video, and
// SCARED's carry no flow either.
bool writes_flow(const SynthOptions& o, bool compact) {
  return !compact && !o.label_first && o.label_every == 1;
}

void write_mask(const fs::path& dir, const std::string& folder, const std::string& name,
                const cv::Mat& mask) {
  encode_image_file_atomic((dir / folder / (name + ".png")).string(), "PNG", ".png", mask);
}

void write_frames(const fs::path& dir, const SyntheticVideo& video, bool compact) {
  const SynthOptions& o = video.options();
  for (const char* folder : {"left", "right", "disparity", "highlight", "low_texture"}) {
    make_directory(dir / folder, dir);
  }
  if (o.instruments > 0) make_directory(dir / "instrument", dir);
  if (writes_flow(o, compact)) make_directory(dir / "flow", dir);
  for (int t = 0; t < o.frames; ++t) {
    const SynthFrame frame = video.render(t);
    const std::string name = synth_frame_name(t);
    encode_image_file_atomic((dir / "left" / (name + ".png")).string(), "PNG", ".png", frame.left);
    encode_image_file_atomic((dir / "right" / (name + ".png")).string(), "PNG", ".png",
                             frame.right);
    write_mask(dir, "highlight", name, frame.highlight);
    write_mask(dir, "low_texture", name, frame.low_texture);
    if (o.instruments > 0) write_mask(dir, "instrument", name, frame.instrument);
    if (synth_frame_labelled(o, t)) {
      if (compact) {
        write_png16_disparity((dir / "disparity" / (name + ".png")).string(), frame.disparity);
      } else {
        write_pfm((dir / "disparity" / (name + ".pfm")).string(), frame.disparity);
      }
    }
    if (writes_flow(o, compact) && !frame.flow.empty()) {
      write_flo((dir / "flow" / (name + ".flo")).string(), frame.flow);
    }
  }
}

void write_contents(const fs::path& dir, const SyntheticVideo& video, bool compact) {
  write_frames(dir, video, compact);
  write_calibration_file(dir / "calibration.yaml", video);
  const std::string json = options_json(video.options(), video).dump(2) + "\n";
  write_binary_file_atomic((dir / "synth.json").string(), "JSON", json.data(), json.size());
}

// Swaps the finished temporary directory in for `target`, moving an existing one aside first
// and putting it back when the swap fails.
void move_into_place(const fs::path& temporary, const fs::path& target) {
  std::error_code error;
  fs::path previous;
  if (fs::exists(target, error)) {
    previous = sibling(target, "old");
    fs::rename(target, previous, error);
    if (error) fail(target, "cannot move the existing directory aside: " + error.message());
  }
  fs::rename(temporary, target, error);
  if (error) {
    std::error_code ignored;
    if (!previous.empty()) fs::rename(previous, target, ignored);
    fail(target, "cannot rename the finished directory into place: " + error.message());
  }
  if (!previous.empty()) fs::remove_all(previous, error);
}

}  // namespace

void write_synthetic_video(const std::string& dir, const SynthOptions& options, bool force,
                           bool compact) {
  const SyntheticVideo video(options);
  const fs::path target = normalised(dir);
  check_target(target, force);
  if (!target.parent_path().empty()) make_directory(target.parent_path(), target);
  const fs::path temporary = sibling(target, "tmp");
  make_directory(temporary, target);
  try {
    write_contents(temporary, video, compact);
    move_into_place(temporary, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temporary, ignored);
    throw;
  }
}

}  // namespace tistsl::stages
