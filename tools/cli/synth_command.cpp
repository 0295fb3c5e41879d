#include "tools/cli/synth_command.h"

#include <chrono>
#include <functional>
#include <iostream>
#include <memory>
#include <vector>

#include "stages/synth/synth_domain.h"
#include "stages/synth/synth_writer.h"

namespace tistsl::tools {

namespace {

using stages::SynthOptions;

// One flag of `tistsl synth` bound to one SynthOptions member; `preset` copies that member from
// a domain preset when the flag was not given.
struct SynthFlag {
  CLI::Option* option;
  std::function<void(SynthOptions& to, const SynthOptions& from)> preset;
};

template <typename T>
void bind_flag(CLI::App* command, std::vector<SynthFlag>& flags, SynthOptions& s,
               T SynthOptions::*member, const std::string& name, const std::string& help) {
  CLI::Option* option = command->add_option(name, s.*member, help)->capture_default_str();
  flags.push_back({option, [member](SynthOptions& to, const SynthOptions& from) {
                     to.*member = from.*member;
                   }});
}

void add_scene_flags(CLI::App* command, std::vector<SynthFlag>& f, SynthOptions& s) {
  bind_flag(command, f, s, &SynthOptions::width, "--width", "image width, px");
  bind_flag(command, f, s, &SynthOptions::height, "--height", "image height, px");
  bind_flag(command, f, s, &SynthOptions::frames, "--frames", "number of frames");
  bind_flag(command, f, s, &SynthOptions::seed, "--seed", "scene, texture and motion seed");
  bind_flag(command, f, s, &SynthOptions::baseline_mm, "--baseline",
            "stereo baseline, mm (baseline_mm)");
  bind_flag(command, f, s, &SynthOptions::focal_px, "--focal",
            "focal length, px; 0 = from --fov (focal_px)");
  bind_flag(command, f, s, &SynthOptions::fov_deg, "--fov",
            "horizontal field of view, degrees (fov_deg)");
  bind_flag(command, f, s, &SynthOptions::min_depth_mm, "--min-depth",
            "nearest surface depth, mm (min_depth_mm)");
  bind_flag(command, f, s, &SynthOptions::max_depth_mm, "--max-depth",
            "farthest surface depth, mm (max_depth_mm)");
  bind_flag(command, f, s, &SynthOptions::camera_speed_mm, "--motion",
            "peak camera speed, mm per frame (camera_speed_mm)");
  bind_flag(command, f, s, &SynthOptions::camera_rotation_deg, "--rotation",
            "peak camera rotation speed, degrees per frame (camera_rotation_deg)");
  bind_flag(command, f, s, &SynthOptions::deformation_mm, "--deformation",
            "tissue breathing and sliding amplitude, mm (deformation_mm)");
  bind_flag(command, f, s, &SynthOptions::deformation_period, "--deformation-period",
            "breathing period, frames (deformation_period)");
  bind_flag(command, f, s, &SynthOptions::highlight_strength, "--highlights",
            "specular highlight strength, 0 = none (highlight_strength)");
  bind_flag(command, f, s, &SynthOptions::low_texture_fraction, "--low-texture",
            "share of the surface with flat texture, 0..1 (low_texture_fraction)");
}

void add_realism_flags(CLI::App* command, std::vector<SynthFlag>& f, SynthOptions& s) {
  bind_flag(command, f, s, &SynthOptions::palette, "--palette", "tissue colours: pink|liver|pale");
  bind_flag(command, f, s, &SynthOptions::lighting, "--lighting",
            "light colour and ambient: white|warm|cool");
  bind_flag(command, f, s, &SynthOptions::light_motion_mm, "--light-motion",
            "drift of the light around the rig, mm: highlights slide (light_motion_mm)");
  bind_flag(command, f, s, &SynthOptions::vignetting, "--vignetting",
            "brightness lost in the image corners, 0..0.9");
  bind_flag(command, f, s, &SynthOptions::noise_sigma, "--noise",
            "sensor read noise, grey levels std, per view and frame (noise_sigma)");
  bind_flag(command, f, s, &SynthOptions::shot_noise, "--shot-noise",
            "signal-dependent noise, std = value * sqrt(grey level)");
  bind_flag(command, f, s, &SynthOptions::exposure, "--exposure",
            "the sensor's mean gain, every frame and both views (1 = as lit)");
  bind_flag(command, f, s, &SynthOptions::exposure_flicker, "--exposure-flicker",
            "std of the frame's log exposure gain, both views");
  bind_flag(command, f, s, &SynthOptions::white_balance_flicker, "--white-balance-flicker",
            "std of each view's per-channel log gain per frame");
  bind_flag(command, f, s, &SynthOptions::instruments, "--instruments",
            "rigid instrument shafts in front of the tissue, 0..4");
  bind_flag(command, f, s, &SynthOptions::instrument_radius_mm, "--instrument-radius",
            "instrument shaft radius, mm");
  bind_flag(command, f, s, &SynthOptions::instrument_reflectance, "--instrument-reflectance",
            "scale of the instruments' reflectance (1 = the default metal and shaft)");
  bind_flag(command, f, s, &SynthOptions::smoke_density, "--smoke",
            "peak opacity of the drifting smoke, 0..1 (smoke_density)");
  bind_flag(command, f, s, &SynthOptions::motion_blur, "--motion-blur",
            "shutter time as a fraction of the frame interval, 0 = none");
  bind_flag(command, f, s, &SynthOptions::blur_samples, "--blur-samples",
            "sub-frame renders averaged for motion blur, 2..16");
  bind_flag(command, f, s, &SynthOptions::label_every, "--label-every",
            "write disparity for every Nth frame only (frames 0, N, 2N, ...)");
}

}  // namespace

void run_synth(const SynthCommandOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  stages::write_synthetic_video(options.out, options.synth, options.force, options.compact);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const stages::SynthOptions& s = options.synth;
  std::cout << "synthetic video of " << s.frames << " frames " << s.width << "x" << s.height
            << " (seed " << s.seed
            << (options.domain.empty() ? "" : ", " + options.domain + " domain")
            << ", f = " << stages::synth_focal_px(s) << " px, baseline = " << s.baseline_mm
            << " mm) written to " << options.out << " in " << seconds << " s\n";
}

void add_synth_command(CLI::App& app) {
  auto options = std::make_shared<SynthCommandOptions>();
  auto flags = std::make_shared<std::vector<SynthFlag>>();
  stages::SynthOptions& s = options->synth;
  CLI::App* command = app.add_subcommand(
      "synth", "write a synthetic stereo endoscopy video with exact disparity and flow");
  command->add_option("--out", options->out, "output video directory")->required();
  command
      ->add_option("--domain", options->domain,
                   "appearance preset: source (clean) | target (noise, flicker, instruments, "
                   "smoke; values in stages/synth/README.md); flags given override it")
      ->check(CLI::IsMember(stages::synth_domain_names()));
  add_scene_flags(command, *flags, s);
  add_realism_flags(command, *flags, s);
  command->add_flag("--label-first", s.label_first,
                    "write disparity for the first frame only, as SCARED's keyframes");
  command->add_flag("--force", options->force, "replace a non-empty output directory");
  command->add_flag("--compact", options->compact,
                    "disparity as KITTI PNG16 (1/256 px) and no flow, small enough to commit");
  command->callback([options, flags] {
    if (!options->domain.empty()) {
      const SynthOptions preset = stages::apply_synth_domain(options->domain, options->synth);
      for (const SynthFlag& flag : *flags) {
        if (flag.option->count() == 0) flag.preset(options->synth, preset);
      }
    }
    run_synth(*options);
  });
}

}  // namespace tistsl::tools
