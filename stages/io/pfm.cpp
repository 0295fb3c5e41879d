#include "stages/io/pfm.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

// Larger than any real stereo frame; keeps a corrupt header from asking for terabytes.
constexpr int64_t kMaxSide = 100000;

void swap_bytes_of_floats(char* data, size_t count) {
  for (size_t i = 0; i < count; ++i) std::reverse(data + 4 * i, data + 4 * i + 4);
}

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error("PFM '" + path + "': " + rule);
}

bool is_space(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

struct Header {
  int channels = 0;
  int64_t width = 0;
  int64_t height = 0;
  bool little_endian = true;
  size_t data_offset = 0;
};

// Returns the next whitespace-delimited token starting at `pos` and moves `pos` past it.
std::string next_token(std::string_view bytes, size_t& pos) {
  while (pos < bytes.size() && is_space(bytes[pos])) ++pos;
  const size_t begin = pos;
  while (pos < bytes.size() && !is_space(bytes[pos])) ++pos;
  return std::string(bytes.data() + begin, pos - begin);
}

int64_t parse_side(const std::string& path, const std::string& token, const char* name) {
  if (token.empty()) fail(path, std::string("missing ") + name + " in header");
  int64_t value = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  const bool overflow = error == std::errc::result_out_of_range;
  if (!overflow && (error != std::errc() || end != token.data() + token.size())) {
    fail(path, std::string(name) + " must be an integer, got '" + token + "'");
  }
  if (overflow || value < 1 || value > kMaxSide) {
    fail(path, std::string(name) + " must be in 1.." + std::to_string(kMaxSide) + ", got " + token);
  }
  return value;
}

double parse_scale(const std::string& path, const std::string& token) {
  if (token.empty()) fail(path, "missing scale in header");
  char* end = nullptr;
  const double value = std::strtod(token.c_str(), &end);
  if (end != token.c_str() + token.size() || !std::isfinite(value) || value == 0.0) {
    fail(path, "scale must be a finite non-zero number, got '" + token + "'");
  }
  return value;
}

// The header ends at the newline after the scale (trailing blanks allowed); without a newline,
// exactly one whitespace byte ends it, as the format prescribes, so data bytes are never eaten.
size_t end_of_header(const std::string& path, std::string_view bytes, size_t pos) {
  size_t probe = pos;
  while (probe < bytes.size() &&
         (bytes[probe] == ' ' || bytes[probe] == '\t' || bytes[probe] == '\r')) {
    ++probe;
  }
  if (probe < bytes.size() && bytes[probe] == '\n') return probe + 1;
  if (pos < bytes.size() && is_space(bytes[pos])) return pos + 1;
  fail(path, "header must end with whitespace after the scale");
}

Header parse_header(const std::string& path, std::string_view bytes) {
  Header header;
  size_t pos = 0;
  const std::string magic = next_token(bytes, pos);
  if (magic == "Pf") {
    header.channels = 1;
  } else if (magic == "PF") {
    header.channels = 3;
  } else {
    fail(path, "bad magic '" + magic.substr(0, 16) + "' (expected 'Pf' or 'PF')");
  }
  header.width = parse_side(path, next_token(bytes, pos), "width");
  header.height = parse_side(path, next_token(bytes, pos), "height");
  header.little_endian = parse_scale(path, next_token(bytes, pos)) < 0.0;
  header.data_offset = end_of_header(path, bytes, pos);
  return header;
}

// Header, then rows bottom to top, little-endian.
std::string encode(const cv::Mat& image) {
  std::string bytes = std::string(image.channels() == 1 ? "Pf" : "PF") + "\n" +
                      std::to_string(image.cols) + " " + std::to_string(image.rows) + "\n-1\n";
  const size_t row_bytes = image.cols * image.elemSize();
  const bool swap = !host_is_little_endian();
  for (int y = image.rows - 1; y >= 0; --y) {
    const size_t offset = bytes.size();
    bytes.append(reinterpret_cast<const char*>(image.ptr(y)), row_bytes);
    if (swap) swap_bytes_of_floats(bytes.data() + offset, row_bytes / 4);
  }
  return bytes;
}

}  // namespace

cv::Mat read_pfm(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, "PFM");
  return parse_pfm(std::string_view(bytes.data(), bytes.size()), path);
}

cv::Mat parse_pfm(std::string_view bytes, const std::string& name) {
  const Header header = parse_header(name, bytes);
  const uint64_t row_bytes = static_cast<uint64_t>(header.width) * header.channels * 4;
  const uint64_t expected = row_bytes * static_cast<uint64_t>(header.height);
  const uint64_t found = bytes.size() - header.data_offset;
  if (found < expected) {
    fail(name, "truncated data: expected " + std::to_string(expected) + " bytes for " +
                   std::to_string(header.width) + "x" + std::to_string(header.height) + ", found " +
                   std::to_string(found));
  }
  if (found > expected) {
    fail(name, "expected " + std::to_string(expected) + " data bytes, found " +
                   std::to_string(found) + " (trailing bytes)");
  }
  cv::Mat image(static_cast<int>(header.height), static_cast<int>(header.width),
                CV_32FC(header.channels));
  const bool swap = header.little_endian != host_is_little_endian();
  for (int64_t file_row = 0; file_row < header.height; ++file_row) {
    char* dst = reinterpret_cast<char*>(image.ptr(static_cast<int>(header.height - 1 - file_row)));
    std::memcpy(dst, bytes.data() + header.data_offset + file_row * row_bytes, row_bytes);
    if (swap) swap_bytes_of_floats(dst, row_bytes / 4);
  }
  return image;
}

void write_pfm(const std::string& path, const cv::Mat& image) {
  if (image.empty() || (image.type() != CV_32FC1 && image.type() != CV_32FC3)) {
    throw std::invalid_argument("write_pfm '" + path +
                                "': image must be a non-empty CV_32FC1 or CV_32FC3 matrix");
  }
  const std::string bytes = encode(image);
  write_binary_file_atomic(path, "PFM", bytes.data(), bytes.size());
}

}  // namespace tistsl::stages
