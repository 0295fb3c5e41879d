#include "stages/io/float_tiff.h"

#include <opencv2/core/check.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

const char* const kFormat = "TIFF";

// libtiff's COMPRESSION_NONE. Naming any compression matters in OpenCV 4.6: without the parameter
// a CV_32FC3 image is written as lossy SGI LogLuv (1.1 -> 1.0795, NaN -> 0), and imencode returns
// true with an empty buffer for float images.
constexpr int kTiffCompressionNone = 1;

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error(std::string(kFormat) + " '" + path + "': " + rule);
}

bool has_tiff_signature(const std::vector<char>& bytes) {
  if (bytes.size() < 4) return false;
  const std::string head(bytes.data(), 4);
  return head == std::string("II*\0", 4) || head == std::string("MM\0*", 4);
}

}  // namespace

cv::Mat read_float_tiff(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, kFormat);
  if (!has_tiff_signature(bytes))
    fail(path, "not a TIFF file (expected an 'II*' or 'MM*' signature)");
  const cv::Mat image = decode_image(bytes, path, kFormat);
  if (image.type() != CV_32FC1 && image.type() != CV_32FC3) {
    fail(path,
         "must hold float32 samples in 1 or 3 channels, got " + cv::typeToString(image.type()));
  }
  return image;
}

void write_float_tiff(const std::string& path, const cv::Mat& image) {
  if (image.empty() || (image.type() != CV_32FC1 && image.type() != CV_32FC3)) {
    throw std::invalid_argument("write_float_tiff '" + path +
                                "': image must be a non-empty CV_32FC1 or CV_32FC3 matrix");
  }
  encode_image_file_atomic(path, kFormat, ".tiff", image,
                           {cv::IMWRITE_TIFF_COMPRESSION, kTiffCompressionNone});
}

}  // namespace tistsl::stages
