// The `training` block of a protocol config (protocol_config.h): TrainConfig keys in `common`
// and per stage, the stages' names and `from` links, and the training seeds. Used by
// protocol_config.cpp; errors as ConfigReader's. Stateless, thread-safe.
#pragma once

#include <string>

#include "tools/protocol/config_reader.h"
#include "tools/protocol/protocol_config.h"

namespace tistsl::tools {

// Reads and checks the block: every stage a valid TrainConfig (with placeholders for what the
// runner fills in), `from` naming a stage listed before or "init", shared stages starting from
// shared ones. `protocol` sets the defaults: synthetic stages read stereo video directories and
// its pretrain stages are shared (they train on the source videos).
ProtocolTraining read_training(const ConfigReader& r, const std::string& protocol);

// Reads the generic TrainConfig keys of one object into `config`: each row of
// stages::train_fields() with protocol = true (integers with the row's lower bound) and "crop"
// ("HxW"). Absent keys leave `config` as it is; no other rule is checked here.
void read_train_keys(const ConfigReader& r, stages::TrainConfig& config);

}  // namespace tistsl::tools
