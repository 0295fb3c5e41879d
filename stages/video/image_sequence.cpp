#include "stages/video/image_sequence.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "stages/io/binary_file.h"
#include "stages/video/pair_source.h"

namespace tistsl::stages {

namespace {

namespace fs = std::filesystem;

std::string size_text(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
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

// Compares the digit runs starting at a[i] and b[j] by value; advances i and j past them.
int compare_numbers(const std::string& a, std::size_t& i, const std::string& b, std::size_t& j) {
  const auto run_end = [](const std::string& s, std::size_t k) {
    while (k < s.size() && std::isdigit(static_cast<unsigned char>(s[k]))) ++k;
    return k;
  };
  const std::size_t a_end = run_end(a, i);
  const std::size_t b_end = run_end(b, j);
  std::size_t a_start = i, b_start = j;
  while (a_start + 1 < a_end && a[a_start] == '0') ++a_start;
  while (b_start + 1 < b_end && b[b_start] == '0') ++b_start;
  int order = 0;
  if (a_end - a_start != b_end - b_start) {
    order = a_end - a_start < b_end - b_start ? -1 : 1;
  } else {
    order = a.compare(a_start, a_end - a_start, b, b_start, b_end - b_start);
  }
  if (order == 0 && a_end - i != b_end - j) order = a_end - i < b_end - j ? -1 : 1;
  i = a_end;
  j = b_end;
  return order;
}

class FolderPairs : public PairSource {
 public:
  explicit FolderPairs(const std::string& root)
      : left_(list_image_files((fs::path(root) / "left").string())),
        right_(list_image_files((fs::path(root) / "right").string())) {
    if (left_.size() != right_.size()) {
      throw std::runtime_error("video directory '" + root + "': left/ has " +
                               std::to_string(left_.size()) + " images but right/ has " +
                               std::to_string(right_.size()));
    }
    size_ = read_bgr_image(left_[0]).size();
    const cv::Size right_size = read_bgr_image(right_[0]).size();
    if (right_size != size_) {
      throw std::runtime_error("video directory '" + root + "': '" + left_[0] + "' is " +
                               size_text(size_) + " but '" + right_[0] + "' is " +
                               size_text(right_size));
    }
  }

  std::size_t count() const override { return left_.size(); }
  cv::Size size() const override { return size_; }
  std::string name(std::size_t raw) const override { return fs::path(left_[raw]).stem().string(); }

  void read(std::size_t raw, cv::Mat& left, cv::Mat& right) override {
    left = checked(left_[raw]);
    right = checked(right_[raw]);
  }

 private:
  cv::Mat checked(const std::string& path) const {
    cv::Mat image = read_bgr_image(path);
    if (image.size() != size_) {
      throw std::runtime_error("image '" + path + "': is " + size_text(image.size()) +
                               " but the first frame is " + size_text(size_));
    }
    return image;
  }

  std::vector<std::string> left_, right_;
  cv::Size size_;
};

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool a_digit = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool b_digit = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (a_digit && b_digit) {
      const int order = compare_numbers(a, i, b, j);
      if (order != 0) return order < 0;
      continue;
    }
    if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}

bool is_image_file(const std::string& path) {
  static const char* const kExtensions[] = {".png",  ".jpg", ".jpeg", ".tif",
                                            ".tiff", ".bmp", ".ppm"};
  const std::string ext = lower_extension(path);
  return std::any_of(std::begin(kExtensions), std::end(kExtensions),
                     [&](const char* known) { return ext == known; });
}

std::vector<std::string> list_image_files(const std::string& folder) {
  std::error_code error;
  if (!fs::exists(folder, error)) {
    throw std::runtime_error("image folder '" + folder + "': does not exist");
  }
  if (!fs::is_directory(folder, error)) {
    throw std::runtime_error("image folder '" + folder + "': is not a folder");
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.' || !entry.is_regular_file(error)) continue;
    if (is_image_file(name)) names.push_back(name);
  }
  if (names.empty()) {
    throw std::runtime_error("image folder '" + folder +
                             "': holds no images (png, jpg, jpeg, tif, tiff, bmp, ppm)");
  }
  std::sort(names.begin(), names.end(), natural_less);
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& name : names) paths.push_back((fs::path(folder) / name).string());
  return paths;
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

std::unique_ptr<PairSource> open_image_folders(const std::string& root) {
  return std::make_unique<FolderPairs>(root);
}

}  // namespace tistsl::stages
