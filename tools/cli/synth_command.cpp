#include "tools/cli/synth_command.h"

#include <chrono>
#include <iostream>
#include <memory>

#include "stages/synth/synth_writer.h"

namespace tistsl::tools {

void run_synth(const SynthCommandOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  stages::write_synthetic_video(options.out, options.synth, options.force,
                                options.compact);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const stages::SynthOptions& s = options.synth;
  std::cout << "synthetic video of " << s.frames << " frames " << s.width << "x" << s.height
            << " (seed " << s.seed << ", f = " << stages::synth_focal_px(s)
            << " px, baseline = " << s.baseline_mm << " mm) written to " << options.out << " in "
            << seconds << " s\n";
}

void add_synth_command(CLI::App& app) {
  auto options = std::make_shared<SynthCommandOptions>();
  stages::SynthOptions& s = options->synth;
  CLI::App* command = app.add_subcommand(
      "synth", "write a synthetic stereo endoscopy video with exact disparity and flow");
  command->add_option("--out", options->out, "output video directory")->required();
  command->add_option("--width", s.width, "image width, px")->capture_default_str();
  command->add_option("--height", s.height, "image height, px")->capture_default_str();
  command->add_option("--frames", s.frames, "number of frames")->capture_default_str();
  command->add_option("--seed", s.seed, "scene, texture and motion seed")->capture_default_str();
  command->add_option("--baseline", s.baseline_mm, "stereo baseline, mm (baseline_mm)")
      ->capture_default_str();
  command->add_option("--focal", s.focal_px, "focal length, px; 0 = from --fov (focal_px)")
      ->capture_default_str();
  command->add_option("--fov", s.fov_deg, "horizontal field of view, degrees (fov_deg)")
      ->capture_default_str();
  command->add_option("--min-depth", s.min_depth_mm, "nearest surface depth, mm (min_depth_mm)")
      ->capture_default_str();
  command->add_option("--max-depth", s.max_depth_mm, "farthest surface depth, mm (max_depth_mm)")
      ->capture_default_str();
  command
      ->add_option("--motion", s.camera_speed_mm,
                   "peak camera speed, mm per frame (camera_speed_mm)")
      ->capture_default_str();
  command
      ->add_option("--rotation", s.camera_rotation_deg,
                   "peak camera rotation speed, degrees per frame (camera_rotation_deg)")
      ->capture_default_str();
  command
      ->add_option("--deformation", s.deformation_mm,
                   "tissue breathing and sliding amplitude, mm (deformation_mm)")
      ->capture_default_str();
  command
      ->add_option("--deformation-period", s.deformation_period,
                   "breathing period, frames (deformation_period)")
      ->capture_default_str();
  command
      ->add_option("--highlights", s.highlight_strength,
                   "specular highlight strength, 0 = none (highlight_strength)")
      ->capture_default_str();
  command
      ->add_option("--low-texture", s.low_texture_fraction,
                   "share of the surface with flat texture, 0..1 (low_texture_fraction)")
      ->capture_default_str();
  command->add_flag("--force", options->force, "replace a non-empty output directory");
  command->add_flag("--compact", options->compact,
                    "disparity as KITTI PNG16 (1/256 px) and no flow, small enough to commit");
  command->callback([options] { run_synth(*options); });
}

}  // namespace tistsl::tools
