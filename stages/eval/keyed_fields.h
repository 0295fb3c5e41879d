// A table of named double fields of a values struct: the metric and confidence tables
// (disparity_metrics.cpp, confidence_metrics.cpp) behind the accessors JSON, CSV and reports read.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

template <typename Values>
struct KeyedField {
  const char* key;
  double Values::*field;
};

template <typename Values, std::size_t N>
class KeyedTable {
 public:
  // `what` names the table in errors ("metric key 7 is not in 0..5").
  constexpr KeyedTable(const char* what, const std::array<KeyedField<Values>, N>& fields)
      : what_(what), fields_(fields) {
    for (std::size_t i = 0; i < N; ++i) keys_[i] = fields[i].key;
  }

  // The keys in table order.
  const std::array<const char*, N>& keys() const { return keys_; }

  // Field `key` (an index into the table) of `values`; std::out_of_range names the table and
  // the valid range.
  double& value(Values& values, std::size_t key) const {
    if (key >= N) {
      throw std::out_of_range(std::string(what_) + " key " + std::to_string(key) +
                              " is not in 0.." + std::to_string(N - 1));
    }
    return values.*fields_[key].field;
  }
  double value(const Values& values, std::size_t key) const {
    return value(const_cast<Values&>(values), key);
  }

 private:
  const char* what_;
  std::array<KeyedField<Values>, N> fields_;
  std::array<const char*, N> keys_{};
};

}  // namespace tistsl::stages
