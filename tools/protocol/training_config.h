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

}  // namespace tistsl::tools
