#include "tools/cli/rectify_command.h"

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "stages/geometry/calibration.h"
#include "stages/geometry/rectification.h"
#include "stages/geometry/vertical_disparity.h"
#include "stages/io/binary_file.h"
#include "stages/io/flo.h"
#include "stages/io/pfm.h"
#include "stages/video/stereo_directory.h"

namespace tistsl::tools {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path normalised(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

// OUT may be absent or an empty directory; anything else would be overwritten or mixed with.
void check_output(const fs::path& out) {
  std::error_code error;
  if (!fs::exists(out, error)) return;
  if (!fs::is_directory(out, error)) {
    throw std::invalid_argument("output '" + out.string() + "': exists and is not a directory");
  }
  if (!fs::is_empty(out, error)) {
    throw std::invalid_argument("output directory '" + out.string() + "': exists and is not empty");
  }
}

json matrix_json(const cv::Mat& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows; ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols; ++c) row.push_back(m.at<double>(r, c));
    rows.push_back(row);
  }
  return rows;
}

json check_json(const stages::VerticalDisparity& v) {
  return {{"matches", v.matches},
          {"median_abs_dy_px", v.median_abs_dy},
          {"mean_abs_dy_px", v.mean_abs_dy}};
}

struct Checks {
  stages::VerticalDisparity before, after;
};

json rectification_json(const stages::Rectifier& rectifier, const std::string& calibration,
                        const RectifyCommandOptions& options, const Checks& checks,
                        std::size_t frames) {
  const stages::StereoGeometry geometry = rectifier.geometry();
  return {{"input", options.input},
          {"calibration", calibration},
          {"image_size", {rectifier.size().width, rectifier.size().height}},
          {"alpha", options.alpha},
          {"zero_disparity", true},
          {"frames", frames},
          {"R1", matrix_json(rectifier.R1())},
          {"R2", matrix_json(rectifier.R2())},
          {"P1", matrix_json(rectifier.P1())},
          {"P2", matrix_json(rectifier.P2())},
          {"Q", matrix_json(rectifier.Q())},
          {"focal_px", geometry.focal_px},
          {"baseline", geometry.baseline},
          {"units", geometry.units},
          {"vertical_disparity_before", check_json(checks.before)},
          {"vertical_disparity_after", check_json(checks.after)}};
}

// Rectifies every frame of `sequence` into `staging`; returns the check on the first frame.
Checks write_frames(stages::StereoSequence& sequence, const stages::Rectifier& rectifier,
                    const fs::path& staging) {
  for (const char* folder : {"left", "right"}) fs::create_directories(staging / folder);
  Checks checks;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const stages::StereoFrame frame = sequence.read(i);
    cv::Mat left, right;
    rectifier.rectify(frame.left, frame.right, left, right);
    if (i == 0) {
      checks.before = stages::measure_vertical_disparity(frame.left, frame.right);
      checks.after = stages::measure_vertical_disparity(left, right);
    }
    const std::string png = frame.name + ".png";
    stages::encode_image_file_atomic((staging / "left" / png).string(), "PNG", ".png", left);
    stages::encode_image_file_atomic((staging / "right" / png).string(), "PNG", ".png", right);
    if (!frame.disparity.empty()) {
      fs::create_directories(staging / "disparity");
      stages::write_pfm((staging / "disparity" / (frame.name + ".pfm")).string(), frame.disparity);
    }
    if (!frame.flow.empty()) {
      fs::create_directories(staging / "flow");
      stages::write_flo((staging / "flow" / (frame.name + ".flo")).string(), frame.flow);
    }
  }
  return checks;
}

void report_checks(const Checks& checks, const std::string& input) {
  std::cout << "vertical disparity before: " << stages::describe(checks.before) << "\n";
  std::cout << "vertical disparity after:  " << stages::describe(checks.after) << "\n";
  const std::string warning =
      stages::vertical_disparity_warning(checks.after, "rectified frame 0 of '" + input + "'");
  if (!warning.empty()) std::cerr << warning << "\n";
}

}  // namespace

void run_rectify(const RectifyCommandOptions& options) {
  if (options.out.empty()) throw std::invalid_argument("--out is required");
  const fs::path out = normalised(options.out);
  check_output(out);
  stages::StereoInputOptions input;
  input.range = {options.first, options.last, options.stride};
  input.layout = stages::parse_stack_layout(options.layout);
  input.calibration = options.calibration;
  input.rectify_enabled = false;  // frames come raw; this command rectifies them itself
  stages::SequencePtr sequence = stages::open_stereo_directory(options.input, input);
  const std::string calibration_path = stages::find_calibration(options.input, options.calibration);
  if (calibration_path.empty()) {
    throw std::runtime_error("video directory '" + options.input +
                             "': no calibration (pass --calibration FILE or put "
                             "calibration.yaml in it)");
  }
  const stages::StereoCalibration calibration = stages::read_calibration(calibration_path);
  const stages::Rectifier rectifier(calibration, sequence->image_size(), {options.alpha, true});

  const fs::path staging =
      out.parent_path() / ("." + out.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(staging);
  try {
    const Checks checks = write_frames(*sequence, rectifier, staging);
    stages::write_calibration((staging / "calibration.yaml").string(),
                              rectifier.rectified_calibration());
    const std::string text =
        rectification_json(rectifier, calibration_path, options, checks, sequence->size()).dump(2);
    stages::write_binary_file_atomic((staging / "rectification.json").string(), "JSON", text.data(),
                                     text.size());
    std::error_code ignored;
    fs::remove(out, ignored);  // an empty directory (checked above), or nothing
    fs::rename(staging, out);
    report_checks(checks, options.input);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
    throw;
  }
  const stages::StereoGeometry geometry = rectifier.geometry();
  std::cout << "rectified " << sequence->size() << " frames of " << rectifier.size().width << "x"
            << rectifier.size().height << " to " << out.string() << " (f " << geometry.focal_px
            << " px, baseline " << geometry.baseline << " " << geometry.units << ")\n";
}

void add_rectify_command(CLI::App& app) {
  auto options = std::make_shared<RectifyCommandOptions>();
  CLI::App* command =
      app.add_subcommand("rectify", "write a rectified copy of a stereo video directory");
  command->add_option("input", options->input, "stereo video directory or stacked video")
      ->required();
  command->add_option("--out", options->out, "output directory (absent or empty)")->required();
  command->add_option("--calibration", options->calibration,
                      "calibration file (default: calibration.yaml in INPUT)");
  command->add_option("--alpha", options->alpha, "0 = valid pixels only, 1 = all, -1 = default")
      ->capture_default_str();
  command->add_option("--layout", options->layout, "top-bottom | side-by-side | none")
      ->capture_default_str();
  command->add_option("--first", options->first, "first frame (0-based)")->capture_default_str();
  command->add_option("--last", options->last, "one past the last frame (0 = end)")
      ->capture_default_str();
  command->add_option("--stride", options->stride, "take every stride-th frame")
      ->capture_default_str();
  command->callback([options] { run_rectify(*options); });
}

}  // namespace tistsl::tools
