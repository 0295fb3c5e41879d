#include "stages/io/binary_file.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& format, const std::string& path,
                       const std::string& rule) {
  throw std::runtime_error(format + " '" + path + "': " + rule);
}

// Unique per process and call, hidden, in the target's directory so the rename stays on one
// file system and is atomic.
std::string temporary_path(const fs::path& target) {
  static std::atomic<int> counter{0};
  const std::string unique = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return (target.parent_path() / ("." + target.filename().string() + ".tmp-" + unique)).string();
}

void remove_quietly(const std::string& path) {
  std::error_code ignored;
  fs::remove(path, ignored);
}

}  // namespace

std::vector<char> read_binary_file(const std::string& path, const std::string& format) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) fail(format, path, "cannot open file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(format, path, "cannot open file");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(format, path, "read error");
  return bytes;
}

void write_binary_file_atomic(const std::string& path, const std::string& format, const char* data,
                              size_t size) {
  const std::string temp = temporary_path(fs::path(path));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) fail(format, path, "cannot create temporary file '" + temp + "'");
    out.write(data, static_cast<std::streamsize>(size));
    out.close();
    if (!out) {
      remove_quietly(temp);
      fail(format, path, "write failed (disk full?)");
    }
  }
  std::error_code error;
  fs::rename(temp, path, error);
  if (error) {
    remove_quietly(temp);
    fail(format, path, "cannot rename temporary file into place: " + error.message());
  }
}

cv::Mat decode_image(const std::vector<char>& bytes, const std::string& path,
                     const std::string& format) {
  if (bytes.empty()) fail(format, path, "empty file");
  cv::Mat image;
  try {
    // imdecode only reads the wrapped buffer.
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(format, path, "cannot decode image: " + e.err);
  }
  if (image.empty()) fail(format, path, "cannot decode image (truncated or not an image)");
  return image;
}

void encode_image_file_atomic(const std::string& path, const std::string& format,
                              const std::string& extension, const cv::Mat& image,
                              const std::vector<int>& params) {
  std::vector<uchar> encoded;
  bool ok = false;
  try {
    ok = cv::imencode(extension, image, encoded, params);
  } catch (const cv::Exception& e) {
    fail(format, path, "cannot encode image: " + e.err);
  }
  // OpenCV 4.6's TIFF encoder can report success with an empty buffer (see float_tiff.cpp).
  if (!ok || encoded.empty()) fail(format, path, "cannot encode image as " + extension);
  write_binary_file_atomic(path, format, reinterpret_cast<const char*>(encoded.data()),
                           encoded.size());
}

}  // namespace tistsl::stages
