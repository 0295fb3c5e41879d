#include "stages/io/image_file.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// libjpeg decodes a truncated file with a warning and grey rows; the missing end-of-image marker
// (FF D9, which entropy-coded data never contains) is what gives it away.
bool jpeg_looks_truncated(const std::vector<char>& bytes) {
  const std::size_t tail = std::min<std::size_t>(bytes.size(), 4096);
  for (std::size_t i = bytes.size() - tail; i + 1 < bytes.size(); ++i) {
    if (static_cast<unsigned char>(bytes[i]) == 0xFF &&
        static_cast<unsigned char>(bytes[i + 1]) == 0xD9) {
      return false;
    }
  }
  return true;
}

}  // namespace

bool is_image_file(const std::string& path) {
  static const char* const kExtensions[] = {".png",  ".jpg", ".jpeg", ".tif",
                                            ".tiff", ".bmp", ".ppm"};
  const std::string ext = lower_extension(path);
  return std::any_of(std::begin(kExtensions), std::end(kExtensions),
                     [&](const char* known) { return ext == known; });
}

cv::Mat to_bgr8(const cv::Mat& image, const std::string& path) {
  if (image.empty()) throw std::runtime_error("image '" + path + "': empty image");
  cv::Mat eight;
  if (image.depth() == CV_8U) {
    eight = image;
  } else if (image.depth() == CV_16U) {
    image.convertTo(eight, CV_8U, 1.0 / 257.0);
  } else {
    throw std::runtime_error("image '" + path +
                             "': holds float or signed samples; expected 8- or 16-bit");
  }
  cv::Mat bgr;
  switch (eight.channels()) {
    case 1:
      cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR);
      break;
    case 3:
      bgr = eight;
      break;
    case 4:
      cv::cvtColor(eight, bgr, cv::COLOR_BGRA2BGR);
      break;
    default:
      throw std::runtime_error("image '" + path + "': has " + std::to_string(eight.channels()) +
                               " channels; expected 1, 3 or 4");
  }
  return bgr;
}

cv::Mat read_bgr_image(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, "image");
  const std::string ext = lower_extension(path);
  if ((ext == ".jpg" || ext == ".jpeg") && !bytes.empty() && jpeg_looks_truncated(bytes)) {
    throw std::runtime_error("image '" + path + "': truncated JPEG (no end-of-image marker)");
  }
  return to_bgr8(decode_image(bytes, path, "image"), path);
}

}  // namespace tistsl::stages
