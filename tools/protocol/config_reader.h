// Typed reads out of one JSON object of a protocol config, each error one line naming the file,
// the key path and the rule: "config 'F': key 'training.stages[1].steps' must be an integer >= 1,
// got -3". Used by protocol_config.cpp and synthetic_config.cpp. A Reader refers to the JSON
// value and source name it was built from, which must outlive it. Thread-safe for reading.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace tistsl::tools {

class ConfigReader {
 public:
  // Throws unless `object` is a JSON object; `path` is its key path ("" = the document).
  ConfigReader(const std::string& source, const nlohmann::json& object, std::string path);

  // Throws std::runtime_error("config 'SOURCE': key 'PATH.KEY' RULE").
  [[noreturn]] void fail(const std::string& key, const std::string& rule) const;

  // Throws for a key outside `allowed` (keys starting with '_' are comments).
  void only(const std::set<std::string>& allowed) const;

  bool has(const std::string& key) const { return object_.contains(key); }
  const nlohmann::json& raw(const std::string& key) const { return object_.at(key); }
  ConfigReader object(const std::string& key) const;
  // Element i of the list `key`, and the list's length (0 when absent; throws for a non-list).
  ConfigReader element(const std::string& key, std::size_t i) const;
  std::size_t list_size(const std::string& key) const;

  // Each leaves `out` as it is when the key is absent, and throws naming the rule otherwise.
  void get(const std::string& key, std::string& out) const;
  void get(const std::string& key, bool& out) const;
  void get(const std::string& key, double& out) const;  // finite
  void get(const std::string& key, std::vector<std::string>& out) const;
  void get(const std::string& key, std::vector<int>& out) const;  // integers >= 1
  // A list of integers in [0, 2^53] (seeds, which JSON carries exactly up to 2^53).
  void get_seeds(const std::string& key, std::vector<uint64_t>& out) const;

  // A typed value: the string at `key` read with `parse(text, what)`, which throws
  // std::invalid_argument("WHAT RULE, got 'x'") with WHAT = "config 'SOURCE': key 'PATH.KEY'", the
  // same wording as fail(); the parsers of stages/ (parse_device_choice, ...) take such a `what`.
  template <typename Value, typename Parse>
  void get_parsed(const std::string& key, Value& out, Parse parse) const {
    if (!has(key)) return;
    std::string text;
    get(key, text);
    out = parse(text, "config '" + source_ + "': key '" + child_path(key) + "'");
  }

  // An integer in [min, INT_MAX].
  template <typename Int>
  void get_int(const std::string& key, Int& out, int64_t min) const {
    if (!has(key)) return;
    const nlohmann::json& value = raw(key);
    if (!value.is_number_integer() || value.get<int64_t>() < min ||
        value.get<int64_t>() > std::numeric_limits<int>::max()) {
      fail(key, "must be an integer >= " + std::to_string(min) + ", got " + value.dump());
    }
    out = static_cast<Int>(value.get<int64_t>());
  }

 private:
  std::string child_path(const std::string& key) const;

  const std::string& source_;
  const nlohmann::json& object_;
  std::string path_;
};

}  // namespace tistsl::tools
