#include "tools/protocol/synthetic_data.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "stages/synth/synth_writer.h"
#include "stages/video/stereo_directory.h"
#include "tools/protocol/synthetic_config.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

// The synth.json values that tell whether a video is the one the config asks for: its size,
// length, seed, labels and the domain preset's look.
nlohmann::json identity(const stages::SynthOptions& o) {
  return {{"width_px", o.width},
          {"height_px", o.height},
          {"frames", o.frames},
          {"seed", o.seed},
          {"label_first", o.label_first},
          {"palette", o.palette},
          {"lighting", o.lighting},
          {"instruments", o.instruments},
          {"smoke_density", o.smoke_density},
          {"noise_sigma_grey", o.noise_sigma}};
}

// Throws unless the video in `dir` was written with `options`' identity.
void check_existing(const fs::path& dir, const stages::SynthOptions& options) {
  std::ifstream in(dir / "synth.json");
  if (!in) {
    throw std::runtime_error("synthetic video '" + dir.string() +
                             "': exists without synth.json, so it is not a generated video; "
                             "remove it or choose another --out");
  }
  std::ostringstream text;
  text << in.rdbuf();
  nlohmann::json written;
  try {
    written = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::parse_error& error) {
    throw std::runtime_error("synthetic video '" + dir.string() + "': synth.json is not JSON");
  }
  const nlohmann::json wanted = identity(options);
  for (const auto& item : wanted.items()) {
    if (written.contains(item.key()) && written[item.key()] == item.value()) continue;
    throw std::runtime_error("synthetic video '" + dir.string() + "': was written with " +
                             item.key() + " " + written.value(item.key(), nlohmann::json()).dump() +
                             ", the config asks for " + item.value().dump() +
                             "; remove it or choose another --out");
  }
}

void write_video(const ProtocolConfig& c, const std::string& split, uint64_t seed, bool dry_run,
                 ProtocolTimings& timings, std::ostream& log) {
  const fs::path dir = synthetic_video_dir(c, split, seed);
  const stages::SynthOptions options = synthetic_video_options(c.synthetic, split, seed);
  const std::string step = "data/" + split + "/seed_" + std::to_string(seed);
  if (fs::exists(dir)) {
    check_existing(dir, options);
    log << "  " << step << ": reusing " << dir.string() << "\n";
    return;
  }
  log << "  " << step << ": " << (dry_run ? "would write " : "writing ") << options.frames
      << " frames of " << options.width << "x" << options.height << " ("
      << synthetic_split(c.synthetic, split).domain << " domain, "
      << (options.label_first ? "frame 0 labelled" : "every frame labelled") << ")\n";
  if (dry_run) return;
  const WallClock clock;
  stages::write_synthetic_video(dir.string(), options, false);
  timings.record(step, clock.seconds());
}

}  // namespace

std::string synthetic_video_dir(const ProtocolConfig& config, const std::string& split,
                                uint64_t seed) {
  return (fs::path(config.out) / "data" / split / ("seed_" + std::to_string(seed))).string();
}

std::vector<std::string> synthetic_video_dirs(const ProtocolConfig& config,
                                              const std::string& split) {
  std::vector<std::string> dirs;
  for (uint64_t seed : synthetic_split(config.synthetic, split).seeds) {
    dirs.push_back(synthetic_video_dir(config, split, seed));
  }
  return dirs;
}

void write_synthetic_data(const ProtocolConfig& config, bool dry_run, ProtocolTimings& timings,
                          std::ostream& log) {
  log << "data: " << config.synthetic.source.seeds.size() << " source, "
      << config.synthetic.train.seeds.size() << " target training and "
      << config.synthetic.test.seeds.size() << " held-out videos\n";
  for (const std::string& split : synthetic_split_names()) {
    for (uint64_t seed : synthetic_split(config.synthetic, split).seeds) {
      write_video(config, split, seed, dry_run, timings, log);
    }
  }
}

ProtocolConfig with_source_videos(ProtocolConfig config) {
  for (ProtocolStage& stage : config.training.stages) {
    if (stage.shared && stage.train.data.empty()) {
      stage.train.data = synthetic_video_dirs(config, "source");
    }
  }
  return config;
}

std::vector<ProtocolFold> synthetic_folds(const ProtocolConfig& config) {
  std::vector<ProtocolFold> folds;
  for (uint64_t seed : config.training.seeds) {
    ProtocolFold fold;
    fold.name = "seed_" + std::to_string(seed);
    fold.train_roots = synthetic_video_dirs(config, "train");
    fold.test_root = (fs::path(config.out) / "data" / "test").string();
    fold.seed = seed;
    folds.push_back(std::move(fold));
  }
  return folds;
}

stages::Dataset open_synthetic_test_data(const ProtocolConfig& config) {
  stages::Dataset dataset;
  dataset.kind = "synthetic";
  dataset.root = (fs::path(config.out) / "data" / "test").string();
  stages::StereoInputOptions options;
  options.range.last = config.test_frames;
  for (const std::string& dir : synthetic_video_dirs(config, "test")) {
    stages::DatasetSequence sequence;
    sequence.sequence = stages::open_stereo_directory(dir, options);
    for (std::size_t i = 0; i < sequence.sequence->size(); ++i) sequence.labelled.push_back(i);
    dataset.sequences.push_back(std::move(sequence));
  }
  return dataset;
}

TestSet planned_synthetic_test_set(const ProtocolConfig& config) {
  TestSet set;
  set.dataset.root = (fs::path(config.out) / "data" / "test").string();
  for (uint64_t seed : config.synthetic.test.seeds) {
    TestSequence test;
    test.index = set.sequences.size();
    test.name = "seed_" + std::to_string(seed);
    test.slug = test.name;
    set.sequences.push_back(std::move(test));
  }
  return set;
}

}  // namespace tistsl::tools
