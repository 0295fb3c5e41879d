// The parts of a protocol config that only `tistsl protocol synthetic` uses: the `synthetic` block
// (the videos to generate) and the paper's Table III rows that its methods stand for.
//
//   synthetic  {width, height (px, every video),
//               source: {domain, frames, seeds}   fully labelled, for the pretrain stages,
//               train:  {domain, frames, seeds}   only frame 0 labelled (label_first), for I2V
//                                                 and V2V: one keyframe label per video,
//               test:   {domain, frames, seeds}}  fully labelled, held out
// Domains are stages::apply_synth_domain presets (source | target; defaults source, target,
// target); each seed gives one video. Stateless, thread-safe.
#pragma once

#include <string>
#include <vector>

#include "stages/synth/synth_options.h"
#include "tools/protocol/config_reader.h"
#include "tools/protocol/protocol_config.h"

namespace tistsl::tools {

// A row of the paper's Table III by its label here, and the training stage that defines it.
struct TableThreeRow {
  std::string name;         // P, R1, ..., R5
  std::string stage;        // pretrain | i2v | v2v
  bool video = false;       // trained on unlabelled video (not no_video)
  bool fvp = false;         // the student's clip term in FVP mode (not no_fvp)
  bool stcfm = false;       // ST-CFM weighting (not no_stcfm)
  std::string description;  // one line for table.md
};

// P (pretraining on the source domain), R1 (I2V, no video), R2 (I2V), R3 (I2V without FVP: the
// student learns from video in IP mode), R4 (V2V without ST-CFM), R5 (V2V).
const std::vector<TableThreeRow>& table_three_rows();

// The row called `name`, or nullptr.
const TableThreeRow* find_table_three_row(const std::string& name);

// "source", "train", "test": the splits of the block, in the order they are generated.
const std::vector<std::string>& synthetic_split_names();

// The split called `name` (one of synthetic_split_names()); throws std::invalid_argument otherwise.
const SyntheticSplit& synthetic_split(const ProtocolSynthetic& synthetic, const std::string& name);

// The generator options of video `seed` of split `name`: the split's domain preset, size and
// frames, labels on every frame except for "train" (frame 0 only).
stages::SynthOptions synthetic_video_options(const ProtocolSynthetic& synthetic,
                                             const std::string& name, uint64_t seed);

// Reads the `synthetic` block; throws as ConfigReader does (unknown key, bad domain, frames < 1).
ProtocolSynthetic read_synthetic(const ConfigReader& r);

// Checks a synthetic config after command line overrides; throws std::runtime_error("config
// 'F': key 'K' RULE"): no train or test seed, a held-out seed that is also a training or source
// seed, source videos missing for a pretrain stage that trains on them, video size rejected by
// the generator, training videos shorter than a clip, test videos shorter than 2 frames, or a
// method whose row is named P or R1..R5 but whose training stage is not that Table III row.
void validate_synthetic(const ProtocolConfig& config);

}  // namespace tistsl::tools
