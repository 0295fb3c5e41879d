#include "tools/protocol/protocol_timings.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "stages/eval/results_text.h"

namespace tistsl::tools {

ProtocolTimings::ProtocolTimings(std::string path) : path_(std::move(path)) {
  if (path_.empty() || !std::filesystem::exists(path_)) return;
  std::ifstream in(path_);
  std::ostringstream text;
  text << in.rdbuf();
  try {
    const nlohmann::json json = nlohmann::json::parse(text.str());
    for (const nlohmann::json& step : json.at("steps")) {
      steps_.push_back(
          {step.at("step").get<std::string>(), step.at("wall_s").get<double>(), false});
    }
  } catch (const nlohmann::json::exception& error) {
    throw std::runtime_error("timings '" + path_ + "': not a timings file (" + error.what() +
                             "); remove it to start the timings afresh");
  }
}

void ProtocolTimings::record(const std::string& step, double wall_s) {
  bool found = false;
  for (StepTiming& s : steps_) {
    if (s.step != step) continue;
    s = {step, wall_s, true};
    found = true;
  }
  if (!found) steps_.push_back({step, wall_s, true});
  if (path_.empty()) return;
  nlohmann::json list = nlohmann::json::array();
  for (const StepTiming& s : steps_) list.push_back({{"step", s.step}, {"wall_s", s.wall_s}});
  stages::write_text_file(path_, "JSON", nlohmann::json{{"steps", list}}.dump(1) + "\n");
}

std::optional<double> ProtocolTimings::wall_s(const std::string& step) const {
  for (const StepTiming& s : steps_) {
    if (s.step == step) return s.wall_s;
  }
  return std::nullopt;
}

}  // namespace tistsl::tools
