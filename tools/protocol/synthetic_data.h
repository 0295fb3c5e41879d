// The data of `tistsl protocol synthetic`, generated from the seeds of the config's `synthetic`
// block (synthetic_config.h) with stages::write_synthetic_video:
//   OUT/data/source/seed_S/  source-domain videos, fully labelled: the pretrain stages' data
//   OUT/data/train/seed_S/   target-domain training videos, frame 0 labelled: I2V and V2V data
//   OUT/data/test/seed_S/    target-domain held-out videos, fully labelled, with flow for TEPE
// A video directory that exists is reused when its synth.json matches what the config asks for
// (so an interrupted protocol continues), and is an error otherwise. The folds are the training
// seeds ("seed_S"): each trains its stages on every target training video with TrainConfig::seed
// = S and tests on every held-out video. Not thread-safe.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "stages/datasets/dataset.h"
#include "tools/protocol/protocol_config.h"
#include "tools/protocol/protocol_data.h"
#include "tools/protocol/protocol_timings.h"

namespace tistsl::tools {

// OUT/data/SPLIT/seed_S.
std::string synthetic_video_dir(const ProtocolConfig& config, const std::string& split,
                                uint64_t seed);

// Every video directory of a split, in seed order.
std::vector<std::string> synthetic_video_dirs(const ProtocolConfig& config,
                                              const std::string& split);

// Writes the videos that are missing (dry run: says which it would write), recording each
// video's generation time under "data/SPLIT/seed_S". Throws std::runtime_error naming the
// directory when an existing one was written with other options, or as write_synthetic_video.
void write_synthetic_data(const ProtocolConfig& config, bool dry_run, ProtocolTimings& timings,
                          std::ostream& log);

// `config` with the source videos as the data of every stage that trains on them (shared
// stages without data of their own).
ProtocolConfig with_source_videos(ProtocolConfig config);

// One fold per training seed.
std::vector<ProtocolFold> synthetic_folds(const ProtocolConfig& config);

// The held-out videos (first config.test_frames frames; 0 = all) as one dataset. Throws as
// open_stereo_directory.
stages::Dataset open_synthetic_test_data(const ProtocolConfig& config);

// The held-out sequences by name only, no dataset: the plan of a dry run, before any video exists.
TestSet planned_synthetic_test_set(const ProtocolConfig& config);

}  // namespace tistsl::tools
