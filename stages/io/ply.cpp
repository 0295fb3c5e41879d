#include "stages/io/ply.h"

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <stdexcept>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

const char* const kFormat = "PLY";
constexpr int64_t kMaxPoints = 1000000000;
constexpr size_t kMaxHeaderBytes = 4096;
const char* const kPositionAndColor =
    "property float x\nproperty float y\nproperty float z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n";
const char* const kConfidence = "property float confidence\n";

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error(std::string(kFormat) + " '" + path + "': " + rule);
}

std::string header(size_t count, bool with_confidence) {
  return "ply\nformat binary_little_endian 1.0\ncomment written by tistsl\nelement vertex " +
         std::to_string(count) + "\n" + kPositionAndColor + (with_confidence ? kConfidence : "") +
         "end_header\n";
}

struct Layout {
  int64_t count = 0;
  bool with_confidence = false;
  size_t data_offset = 0;
};

// Reads the header line by line; the only free parts are comments and the vertex count.
Layout parse_header(const std::string& path, const std::vector<char>& bytes) {
  const std::string marker = "\nend_header\n";
  const std::string head(bytes.data(), std::min<size_t>(bytes.size(), kMaxHeaderBytes));
  const size_t end = head.find(marker, 3);
  if (head.compare(0, 4, "ply\n") != 0 || end == std::string::npos) {
    fail(path,
         "not a PLY file written by write_ply (expected 'ply' ... 'end_header' in the "
         "first 4096 bytes)");
  }
  std::istringstream lines(head.substr(4, end + 1 - 4));
  std::string line;
  std::string properties;
  Layout layout;
  bool have_format = false;
  bool have_element = false;
  while (std::getline(lines, line)) {
    if (line.rfind("comment", 0) == 0) continue;
    if (line == "format binary_little_endian 1.0" && !have_format) {
      have_format = true;
    } else if (line.rfind("element vertex ", 0) == 0 && !have_element) {
      have_element = true;
      const std::string count = line.substr(15);
      if (count.empty() || count.size() > 10 ||
          count.find_first_not_of("0123456789") != std::string::npos ||
          std::stoll(count) > kMaxPoints) {
        fail(path, "vertex count must be an integer in 0..1e9, got '" + count + "'");
      }
      layout.count = std::stoll(count);
    } else if (line.rfind("property ", 0) == 0 && have_element) {
      properties += line + "\n";
    } else {
      fail(path, "unsupported header line '" + line.substr(0, 64) + "'");
    }
  }
  layout.with_confidence = properties == std::string(kPositionAndColor) + kConfidence;
  if (!have_format || (!layout.with_confidence && properties != kPositionAndColor)) {
    fail(path,
         "header must declare binary_little_endian 1.0 and x y z red green blue "
         "[confidence] vertex properties");
  }
  layout.data_offset = end + marker.size();
  return layout;
}

}  // namespace

void write_ply(const std::string& path, const PointCloud& cloud) {
  const size_t count = cloud.points.size();
  const bool with_confidence = !cloud.confidence.empty();
  if (cloud.colors.size() != count || (with_confidence && cloud.confidence.size() != count)) {
    throw std::invalid_argument("write_ply '" + path +
                                "': colors and confidence need one entry per point");
  }
  std::string bytes = header(count, with_confidence);
  bytes.reserve(bytes.size() + count * (with_confidence ? 19 : 15));
  for (size_t i = 0; i < count; ++i) {
    append_little_endian(bytes, cloud.points[i].x);
    append_little_endian(bytes, cloud.points[i].y);
    append_little_endian(bytes, cloud.points[i].z);
    const cv::Vec3b& bgr = cloud.colors[i];
    bytes += {static_cast<char>(bgr[2]), static_cast<char>(bgr[1]), static_cast<char>(bgr[0])};
    if (with_confidence) append_little_endian(bytes, cloud.confidence[i]);
  }
  write_binary_file_atomic(path, kFormat, bytes.data(), bytes.size());
}

PointCloud read_ply(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, kFormat);
  const Layout layout = parse_header(path, bytes);
  const size_t stride = layout.with_confidence ? 19 : 15;
  const uint64_t expected = static_cast<uint64_t>(layout.count) * stride;
  const uint64_t found = bytes.size() - layout.data_offset;
  if (found != expected) {
    fail(path, "expected " + std::to_string(expected) + " data bytes for " +
                   std::to_string(layout.count) + " vertices, found " + std::to_string(found) +
                   (found < expected ? " (truncated)" : " (trailing bytes)"));
  }
  PointCloud cloud;
  for (int64_t i = 0; i < layout.count; ++i) {
    const char* vertex = bytes.data() + layout.data_offset + i * stride;
    cloud.points.emplace_back(load_little_endian<float>(vertex),
                              load_little_endian<float>(vertex + 4),
                              load_little_endian<float>(vertex + 8));
    const auto* rgb = reinterpret_cast<const unsigned char*>(vertex + 12);
    cloud.colors.emplace_back(rgb[2], rgb[1], rgb[0]);
    if (layout.with_confidence) cloud.confidence.push_back(load_little_endian<float>(vertex + 15));
  }
  return cloud;
}

}  // namespace tistsl::stages
