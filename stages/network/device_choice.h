// The device a network runs on, as the command line names it, without LibTorch, so that flags hold
// it typed (stages/network/network_loading.h turns it into a torch::Device and checks that the
// build can reach it).
#pragma once

#include <cctype>
#include <stdexcept>
#include <string>

namespace tistsl::stages {

struct DeviceChoice {
  enum class Kind { kCpu, kCuda };
  Kind kind = Kind::kCpu;
  int index = -1;  // cuda:N; -1 = "cuda", the current CUDA device

  bool gpu() const { return kind == Kind::kCuda; }
  bool operator==(const DeviceChoice& other) const {
    return kind == other.kind && index == other.index;
  }
};

// "cpu", "cuda" or "cuda:N": the names parse_device_choice reads.
inline std::string device_choice_name(const DeviceChoice& device) {
  if (!device.gpu()) return "cpu";
  return device.index < 0 ? "cuda" : "cuda:" + std::to_string(device.index);
}

// Reads "cpu" | "cuda" | "cuda:N" where text enters: a flag, a stage option, a config key `what`.
// Throws std::invalid_argument "--device must be cpu, cuda or cuda:N, got 'x'".
inline DeviceChoice parse_device_choice(const std::string& name,
                                        const std::string& what = "--device") {
  if (name == "cpu") return {};
  if (name == "cuda") return {DeviceChoice::Kind::kCuda, -1};
  const std::string prefix = "cuda:";
  const std::string digits = name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : "";
  // N <= 127: LibTorch holds a device index in 8 bits.
  bool number = !digits.empty() && digits.size() <= 3;
  for (const char c : digits) number = number && std::isdigit(static_cast<unsigned char>(c));
  number = number && std::stoi(digits) <= 127;
  if (!number) {
    throw std::invalid_argument(what + " must be cpu, cuda or cuda:N, got '" + name + "'");
  }
  return {DeviceChoice::Kind::kCuda, std::stoi(digits)};
}

}  // namespace tistsl::stages
