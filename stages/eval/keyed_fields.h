// A table of named double fields of a values struct: the metric and confidence tables
// (disparity_metrics.cpp, confidence_metrics.cpp) and the accessors JSON, CSV and reports read.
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

// The keys in table order.
template <typename Values, std::size_t N>
std::array<const char*, N> keys_of(const std::array<KeyedField<Values>, N>& table) {
  std::array<const char*, N> keys{};
  for (std::size_t i = 0; i < N; ++i) keys[i] = table[i].key;
  return keys;
}

// Field `key` (an index into the table) of `values`; std::out_of_range names `what` and the
// valid range.
template <typename Values, std::size_t N>
double& field_of(const std::array<KeyedField<Values>, N>& table, Values& values, std::size_t key,
                 const char* what) {
  if (key >= N) {
    throw std::out_of_range(std::string(what) + " key " + std::to_string(key) + " is not in 0.." +
                            std::to_string(N - 1));
  }
  return values.*table[key].field;
}

}  // namespace tistsl::stages
