#include "tools/protocol/config_reader.h"

#include <cmath>
#include <stdexcept>

namespace tistsl::tools {

using nlohmann::json;

ConfigReader::ConfigReader(const std::string& source, const json& object, std::string path)
    : source_(source), object_(object), path_(std::move(path)) {
  if (!object_.is_object()) fail("", "must be an object, got " + object_.dump());
}

std::string ConfigReader::child_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void ConfigReader::fail(const std::string& key, const std::string& rule) const {
  const std::string name = key.empty() ? path_ : child_path(key);
  throw std::runtime_error("config '" + source_ + "': key '" + name + "' " + rule);
}

void ConfigReader::only(const std::set<std::string>& allowed) const {
  for (const auto& item : object_.items()) {
    if (item.key().rfind('_', 0) == 0 || allowed.count(item.key())) continue;
    fail(item.key(), "is not a known key");
  }
}

ConfigReader ConfigReader::object(const std::string& key) const {
  return ConfigReader(source_, object_.at(key), child_path(key));
}

ConfigReader ConfigReader::element(const std::string& key, std::size_t i) const {
  return ConfigReader(source_, raw(key).at(i), child_path(key) + "[" + std::to_string(i) + "]");
}

std::size_t ConfigReader::list_size(const std::string& key) const {
  if (!has(key)) return 0;
  if (!raw(key).is_array()) fail(key, "must be a list, got " + raw(key).dump());
  return raw(key).size();
}

void ConfigReader::get(const std::string& key, std::string& out) const {
  if (!has(key)) return;
  if (!raw(key).is_string()) fail(key, "must be a string, got " + raw(key).dump());
  out = raw(key).get<std::string>();
}

void ConfigReader::get(const std::string& key, bool& out) const {
  if (!has(key)) return;
  if (!raw(key).is_boolean()) fail(key, "must be true or false, got " + raw(key).dump());
  out = raw(key).get<bool>();
}

void ConfigReader::get(const std::string& key, double& out) const {
  if (!has(key)) return;
  if (!raw(key).is_number() || !std::isfinite(raw(key).get<double>())) {
    fail(key, "must be a finite number, got " + raw(key).dump());
  }
  out = raw(key).get<double>();
}

void ConfigReader::get(const std::string& key, std::vector<std::string>& out) const {
  if (!has(key)) return;
  const json& value = raw(key);
  bool ok = value.is_array();
  for (const json& item : value) ok = ok && item.is_string();
  if (!ok) fail(key, "must be a list of strings, got " + value.dump());
  out = value.get<std::vector<std::string>>();
}

void ConfigReader::get(const std::string& key, std::vector<int>& out) const {
  if (!has(key)) return;
  const json& value = raw(key);
  bool ok = value.is_array();
  for (const json& item : value) ok = ok && item.is_number_integer() && item.get<int>() >= 1;
  if (!ok) fail(key, "must be a list of integers >= 1, got " + value.dump());
  out = value.get<std::vector<int>>();
}

void ConfigReader::get_seeds(const std::string& key, std::vector<uint64_t>& out) const {
  if (!has(key)) return;
  const json& value = raw(key);
  constexpr int64_t kLargest = int64_t{1} << 53;
  bool ok = value.is_array();
  for (const json& item : value) {
    ok = ok && item.is_number_integer() && item.get<int64_t>() >= 0 &&
         item.get<int64_t>() <= kLargest;
  }
  if (!ok) fail(key, "must be a list of integers in [0, 2^53], got " + value.dump());
  out = value.get<std::vector<uint64_t>>();
}

}  // namespace tistsl::tools
