#include "pipeline/builtin_stages.h"

#include <stdexcept>

#include "stages/datasets/open_dataset.h"
#include "stages/matchers/matcher_choice.h"
#include "stages/matchers/network_matcher.h"
#include "stages/matchers/sgbm_matcher.h"
#include "stages/post/post_stages.h"
#include "stages/post/writers.h"
#include "stages/synth/synthetic_video.h"
#include "stages/video/stereo_directory.h"

namespace tistsl::pipeline {

namespace {

using stages::StageOptions;

std::size_t non_negative(const StageOptions& o, const std::string& key, long long fallback) {
  const long long value = o.get_int(key, fallback);
  if (value < 0) {
    throw std::invalid_argument("--" + key + " must be >= 0, got " + std::to_string(value));
  }
  return static_cast<std::size_t>(value);
}

stages::SequencePtr open_directory(const std::string& input, const StageOptions& o) {
  stages::StereoInputOptions options;
  options.range.first = non_negative(o, "first", 0);
  options.range.last = non_negative(o, "last", 0);
  options.range.stride = non_negative(o, "stride", 1);
  if (options.range.stride < 1) throw std::invalid_argument("--stride must be >= 1, got 0");
  options.layout = stages::parse_stack_layout(o.get("layout", "none"));
  options.calibration = o.get("calibration");
  options.rectify_enabled = o.get_bool("rectify", true);
  return stages::open_stereo_directory(input, options);
}

stages::SequencePtr open_dataset_sequence(const std::string& input, const StageOptions& o) {
  stages::Dataset dataset = stages::open_dataset(input, o.get("dataset", "auto"));
  const std::size_t index = non_negative(o, "sequence", 0);
  if (index >= dataset.sequences.size()) {
    throw std::invalid_argument(
        "dataset '" + input + "': has " + std::to_string(dataset.sequences.size()) +
        " sequences, --set sequence=" + std::to_string(index) + " is out of range");
  }
  return std::move(dataset.sequences[index].sequence);
}

stages::SequencePtr open_synthetic(const std::string&, const StageOptions& o) {
  stages::SynthOptions options;
  options.width = static_cast<int>(o.get_int("width", options.width));
  options.height = static_cast<int>(o.get_int("height", options.height));
  options.frames = static_cast<int>(o.get_int("frames", options.frames));
  options.seed = static_cast<uint64_t>(o.get_int("seed", 0));
  return stages::open_synthetic_sequence(options);
}

std::string out_dir(const StageOptions& o) {
  const std::string out = o.get("out");
  if (out.empty()) throw std::invalid_argument("writers need an output directory (--out)");
  return out;
}

void register_sources(StageRegistry& r) {
  r.add_source("directory",
               "stereo video directory: left/ + right/ images, left/right videos or one stacked "
               "video; calibration.yaml turns rectification on",
               open_directory);
  r.add_source("dataset",
               "a dataset adapter (SCARED, Hamlyn, KITTI, Scene Flow, Middlebury; --set "
               "dataset=KIND, sequence=N)",
               open_dataset_sequence);
  r.add_source("synthetic", "rendered synthetic endoscopy video with exact ground truth",
               open_synthetic);
}

void register_matchers(StageRegistry& r) {
  r.add_matcher(stages::kNetworkMatcherName,
                "TiS-TSL network (IGEV-Stereo + temporal fusion), IP or streaming FVP",
                [](const StageOptions& o) {
                  return stages::create_network_matcher(stages::network_matcher_options_from(o));
                });
  r.add_matcher(stages::kSgbmMatcherName,
                "OpenCV semi-global matching, sub-pixel, left-right checked",
                [](const StageOptions& o) {
                  return stages::create_sgbm_matcher(stages::sgbm_options_from(o));
                });
}

void register_post(StageRegistry& r) {
  r.add_post_process("depth", "depth = f * B / disparity (mm) for calibrated input",
                     [](const StageOptions&) { return stages::create_depth_stage(); });
  r.add_post_process("colour",
                     "picture left | disparity | confidence, one colour range per sequence",
                     [](const StageOptions& o) {
                       stages::VisualisationOptions options;
                       options.min_disparity = static_cast<float>(o.get_double("vis.min", 0));
                       options.max_disparity = static_cast<float>(o.get_double("vis.max", 0));
                       return stages::create_visualisation_stage(options);
                     });
}

void register_sinks(StageRegistry& r) {
  r.add_sink("write_disparity", "disparity/NAME.pfm (px; png16=true adds KITTI PNG16)",
             [](const StageOptions& o) {
               return stages::create_disparity_writer(out_dir(o), o.get_bool("png16", false));
             });
  r.add_sink("write_depth", "depth/NAME.pfm (mm, calibrated input)",
             [](const StageOptions& o) { return stages::create_depth_writer(out_dir(o)); });
  r.add_sink("write_confidence", "confidence/NAME.png (16-bit, W * 65535, bidirectional mode)",
             [](const StageOptions& o) { return stages::create_confidence_writer(out_dir(o)); });
  r.add_sink("write_vis", "vis/NAME.png colour pictures",
             [](const StageOptions& o) { return stages::create_vis_writer(out_dir(o)); });
  r.add_sink("write_pointcloud", "pointcloud/NAME.ply coloured binary PLY (calibrated input)",
             [](const StageOptions& o) { return stages::create_point_cloud_writer(out_dir(o)); });
  r.add_sink("write_video", "vis/video.mp4 of the colour pictures, in frame order",
             [](const StageOptions& o) {
               return stages::create_video_writer(out_dir(o), o.get_double("fps", 10.0));
             });
}

}  // namespace

void register_builtin_stages(StageRegistry& registry) {
  register_sources(registry);
  register_matchers(registry);
  register_post(registry);
  register_sinks(registry);
}

}  // namespace tistsl::pipeline
