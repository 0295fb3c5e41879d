#include "stages/io/flo.h"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

const char* const kFormat = "FLO";
constexpr float kMagic = 202021.25f;
constexpr size_t kHeaderBytes = 12;
// Larger than any real frame; keeps a corrupt header from asking for terabytes.
constexpr int32_t kMaxSide = 100000;

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error(std::string(kFormat) + " '" + path + "': " + rule);
}

int32_t checked_side(const std::string& path, int32_t value, const char* name) {
  if (value < 1 || value > kMaxSide) {
    fail(path, std::string(name) + " must be in 1.." + std::to_string(kMaxSide) + ", got " +
                   std::to_string(value));
  }
  return value;
}

}  // namespace

cv::Mat read_flo(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, kFormat);
  return parse_flo(std::string_view(bytes.data(), bytes.size()), path);
}

cv::Mat parse_flo(std::string_view bytes, const std::string& name) {
  if (bytes.size() < kHeaderBytes) {
    fail(name, "header must be 12 bytes, file has " + std::to_string(bytes.size()));
  }
  if (load_little_endian<float>(bytes.data()) != kMagic) {
    fail(name, "bad magic (expected float 202021.25, the bytes 'PIEH')");
  }
  const int32_t width = checked_side(name, load_little_endian<int32_t>(bytes.data() + 4), "width");
  const int32_t height =
      checked_side(name, load_little_endian<int32_t>(bytes.data() + 8), "height");
  const uint64_t expected = static_cast<uint64_t>(width) * static_cast<uint64_t>(height) * 8;
  const uint64_t found = bytes.size() - kHeaderBytes;
  if (found != expected) {
    fail(name, "expected " + std::to_string(expected) + " data bytes for " + std::to_string(width) +
                   "x" + std::to_string(height) + ", found " + std::to_string(found) +
                   (found < expected ? " (truncated)" : " (trailing bytes)"));
  }
  cv::Mat flow(height, width, CV_32FC2);
  std::memcpy(flow.data, bytes.data() + kHeaderBytes, expected);
  little_endian_in_place(reinterpret_cast<char*>(flow.data), expected / 4, 4);
  return flow;
}

void write_flo(const std::string& path, const cv::Mat& flow) {
  if (flow.empty() || flow.type() != CV_32FC2) {
    throw std::invalid_argument("write_flo '" + path +
                                "': flow must be a non-empty CV_32FC2 matrix");
  }
  std::string bytes;
  bytes.reserve(kHeaderBytes + flow.total() * 8);
  append_little_endian(bytes, kMagic);
  append_little_endian(bytes, static_cast<int32_t>(flow.cols));
  append_little_endian(bytes, static_cast<int32_t>(flow.rows));
  for (int y = 0; y < flow.rows; ++y) {
    const float* row = flow.ptr<float>(y);
    for (int i = 0; i < 2 * flow.cols; ++i) append_little_endian(bytes, row[i]);
  }
  write_binary_file_atomic(path, kFormat, bytes.data(), bytes.size());
}

}  // namespace tistsl::stages
