// Whole-file reads, atomic writes, in-memory image coding and little-endian numbers, shared by the
// file-format readers and writers in this folder.
//
// Errors name the format and the file, as in `FLO 'x.flo': cannot open file`, so every format
// reports the same way. All functions are thread-safe for distinct paths.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace tistsl::stages {

// Reads the whole file. Throws std::runtime_error("FORMAT 'PATH': cannot open file") when it is
// missing or unreadable (a directory included).
std::vector<char> read_binary_file(const std::string& path, const std::string& format);

// Writes `size` bytes to a temporary file in the directory of `path` and renames it into place, so
// `path` never holds a half-written file; the temporary file is removed on failure. Throws
// std::runtime_error("FORMAT 'PATH': ...") when the file cannot be created, written or renamed.
void write_binary_file_atomic(const std::string& path, const std::string& format, const char* data,
                              size_t size);

// Decodes the bytes of the image file `path` with cv::imdecode(IMREAD_UNCHANGED), keeping its
// depth and channels. Throws std::runtime_error("FORMAT 'PATH': ...") when they are empty or
// cannot be decoded.
cv::Mat decode_image(const std::vector<char>& bytes, const std::string& path,
                     const std::string& format);

// Encodes `image` with cv::imencode(extension, image, params) and writes it atomically as above.
// Throws std::runtime_error("FORMAT 'PATH': ...") when encoding or writing fails.
void encode_image_file_atomic(const std::string& path, const std::string& format,
                              const std::string& extension, const cv::Mat& image,
                              const std::vector<int>& params = {});

inline bool host_is_little_endian() {
  const uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// Reverses the bytes of each of `count` items of `item_size` bytes on a big-endian host, turning
// little-endian data into host order and back; a no-op on little-endian hosts.
inline void little_endian_in_place(char* data, size_t count, size_t item_size) {
  if (item_size < 2 || host_is_little_endian()) return;
  for (size_t i = 0; i < count; ++i) std::reverse(data + i * item_size, data + (i + 1) * item_size);
}

// Reads a little-endian number from `bytes` (unaligned access is fine).
template <typename T>
T load_little_endian(const char* bytes) {
  char raw[sizeof(T)];
  std::memcpy(raw, bytes, sizeof(T));
  little_endian_in_place(raw, 1, sizeof(T));
  T value;
  std::memcpy(&value, raw, sizeof(T));
  return value;
}

// Appends `value` to `out` in little-endian byte order.
template <typename T>
void append_little_endian(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  little_endian_in_place(raw, 1, sizeof(T));
  out.append(raw, sizeof(T));
}

}  // namespace tistsl::stages
