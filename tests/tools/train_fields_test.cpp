// TrainConfig's one list of settings (stages/training/train_fields.h): every row's flag reaches
// its member on the command line, every protocol row's key reaches it in a protocol config, and
// the checkpoint identity holds exactly the rows that shape the weights.
#include "stages/training/train_fields.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <variant>

#include "tools/cli/train_command.h"
#include "tools/protocol/config_reader.h"
#include "tools/protocol/training_config.h"

namespace tistsl::tools {
namespace {

using stages::TrainConfig;
using stages::TrainField;

// Sets the row's member of `config` to a value other than the default and returns it as JSON,
// with its command-line text in `text` (empty for a flag without a value).
nlohmann::json set_other_value(const TrainField& field, TrainConfig& config, std::string& text) {
  return std::visit(
      [&](auto member) -> nlohmann::json {
        auto& value = config.*member;
        using T = std::decay_t<decltype(value)>;
        if constexpr (std::is_same_v<T, bool>) {
          value = !value;
          text.clear();
        } else if constexpr (std::is_integral_v<T>) {
          value += 3;
          text = std::to_string(value);
        } else if constexpr (std::is_same_v<T, double>) {
          value += 0.25;
          text = nlohmann::json(value).dump();
        } else if constexpr (std::is_same_v<T, std::string>) {
          value = "other";
          text = value;
        } else {
          value = {"other"};
          text = "other";
        }
        return value;
      },
      field.member);
}

nlohmann::json member_json(const TrainField& field, const TrainConfig& config) {
  return std::visit([&](auto member) { return nlohmann::json(config.*member); }, field.member);
}

TEST(TrainFields, KeysAndFlagsAreUnique) {
  std::set<std::string> keys, flags;
  for (const TrainField& field : stages::train_fields()) {
    EXPECT_TRUE(keys.insert(field.key).second) << field.key;
    EXPECT_TRUE(flags.insert(stages::flag_name(field)).second) << field.key;
  }
  EXPECT_GE(keys.size(), 40u);
}

TEST(TrainFields, EveryFlagReachesItsSetting) {
  int checked = 0;
  for (const TrainField& field : stages::train_fields()) {
    if (!field.flag) continue;
    TrainConfig expected;
    std::string text;
    const nlohmann::json value = set_other_value(field, expected, text);
    TrainConfig parsed;
    CLI::App app;
    add_train_field_flags(&app, parsed);
    std::string line = stages::flag_name(field) + (text.empty() ? "" : " " + text);
    if (field.key != "stage") line += " --stage i2v";
    if (field.key != "out") line += " --out run";
    app.parse(line, false);
    EXPECT_EQ(member_json(field, parsed), value) << line;
    ++checked;
  }
  EXPECT_GE(checked, 35);
}

TEST(TrainFields, EveryProtocolKeyReachesItsSetting) {
  const std::string source = "test.json";  // the reader refers to it
  int checked = 0;
  for (const TrainField& field : stages::train_fields()) {
    if (!field.protocol) continue;
    TrainConfig expected;
    std::string text;
    const nlohmann::json object = {{field.key, set_other_value(field, expected, text)}};
    const ConfigReader reader(source, object, "common");
    TrainConfig read;
    read_train_keys(reader, read);
    EXPECT_EQ(member_json(field, read), object.at(field.key)) << field.key;
    ++checked;
  }
  EXPECT_GE(checked, 25);
  const nlohmann::json crop = {{"crop", "64x96"}};
  TrainConfig read;
  read_train_keys(ConfigReader(source, crop, "common"), read);
  EXPECT_EQ(read.crop_height, 64);
  EXPECT_EQ(read.crop_width, 96);
}

TEST(TrainFields, TheIdentityHoldsTheSettingsThatShapeTheWeights) {
  const nlohmann::json defaults = nlohmann::json::parse(training_identity_json(TrainConfig{}));
  for (const TrainField& field : stages::train_fields()) {
    TrainConfig changed;
    std::string text;
    const nlohmann::json value = set_other_value(field, changed, text);
    const nlohmann::json identity = nlohmann::json::parse(training_identity_json(changed));
    const bool shapes = field.identity != TrainField::Identity::kNever;
    EXPECT_EQ(identity.contains(field.key), shapes) << field.key;
    if (shapes) EXPECT_EQ(identity.at(field.key), value) << field.key;
    EXPECT_EQ(defaults.contains(field.key), field.identity == TrainField::Identity::kAlways)
        << field.key;
  }
}

}  // namespace
}  // namespace tistsl::tools
