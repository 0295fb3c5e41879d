// TrainConfig's settings, one row each: the one list from which `tistsl train`'s flags
// (tools/cli/train_command.cpp), a protocol config's training keys (tools/protocol/
// training_config.cpp) and the identity JSON kept in checkpoints (training_identity_json) are
// made. The defaults are those of a default-constructed TrainConfig (TrainerOptions starts from
// them too). A new setting is a member of TrainConfig and a row in train_fields.cpp;
// tests/stages/training/train_fields_test.cpp checks that its flag and its protocol key reach it.
//
// Two settings are spelled their own way on top of their rows: the folders (`--data a,b` on the
// command line, a list `data` in a protocol stage) and the crop (`--crop HxW` / `"crop": "HxW"`,
// stored as crop_height and crop_width). A protocol reads stage, steps, dataset, data, init and
// preset with its own rules (tools/protocol/training_config.cpp), so their rows say protocol =
// false.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "stages/training/train_config.h"

namespace tistsl::stages {

struct TrainField {
  using Member = std::variant<bool TrainConfig::*, int TrainConfig::*, int64_t TrainConfig::*,
                              uint64_t TrainConfig::*, double TrainConfig::*,
                              std::string TrainConfig::*, std::vector<std::string> TrainConfig::*>;
  enum class Identity {
    kAlways,       // the value shapes the trained weights
    kWhenChanged,  // shapes them too, but enters only when not the default, so that checkpoints
                   // written before the setting existed still resume
    kNever,        // how the run is carried out, not what it trains
  };

  std::string key;  // identity and protocol key; the flag is --key with '-' for '_'
  Member member;
  std::string help;
  Identity identity = Identity::kAlways;
  bool flag = true;       // a `tistsl train` flag
  bool required = false;  // a required flag
  bool negated = false;   // bool: the flag is --no-<key> and clears it (augment)
  bool protocol = true;   // a key of a protocol config's training block ("common", stages)
  int64_t min = 0;        // integers: the protocol key's lower bound
};

// Every row: what is trained from what, how it is trained, how the run is carried out.
const std::vector<TrainField>& train_fields();

// "--weight-decay"; "--no-augment" for a negated row.
std::string flag_name(const TrainField& field);

}  // namespace tistsl::stages
