// Asserts that two safetensors weight files hold the same keys with bit-identical tensors.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <string>

#include "model/safetensors.h"

namespace tistsl::testing {

inline void expect_same_weights(const std::string& a, const std::string& b) {
  const model::SafetensorsFile x = model::read_safetensors(a);
  const model::SafetensorsFile y = model::read_safetensors(b);
  ASSERT_EQ(x.tensors.size(), y.tensors.size());
  for (const auto& [key, tensor] : x.tensors) {
    ASSERT_TRUE(y.tensors.count(key)) << key;
    ASSERT_TRUE(torch::equal(tensor, y.tensors.at(key))) << key << " differs";
  }
}

}  // namespace tistsl::testing
