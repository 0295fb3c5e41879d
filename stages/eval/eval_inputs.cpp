#include "stages/eval/eval_inputs.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include "stages/io/float_tiff.h"
#include "stages/io/pfm.h"
#include "stages/io/png16.h"
#include "stages/video/image_sequence.h"

namespace tistsl::stages {

namespace fs = std::filesystem;

const std::vector<std::string> kDisparityExtensions = {".pfm", ".png", ".tif", ".tiff"};
const std::vector<std::string> kFlowExtensions = {".flo"};
const std::vector<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".bmp",
                                                   ".ppm", ".tif", ".tiff"};

namespace {

std::string lower_extension(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

bool matches(const fs::directory_entry& entry, const std::vector<std::string>& extensions) {
  if (!entry.is_regular_file() || entry.path().filename().string().front() == '.') return false;
  return std::find(extensions.begin(), extensions.end(), lower_extension(entry.path())) !=
         extensions.end();
}

std::vector<std::string> matching_files(const fs::path& folder,
                                        const std::vector<std::string>& extensions) {
  std::vector<std::string> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (matches(entry, extensions)) files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return natural_less(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  return files;
}

std::string join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : " ") + item;
  return joined;
}

}  // namespace

std::vector<FileSequence> list_file_sequences(const std::string& folder,
                                              const std::vector<std::string>& extensions,
                                              const std::string& what) {
  const std::string prefix = what + " folder '" + folder + "': ";
  std::error_code error;
  if (!fs::is_directory(folder, error)) throw std::runtime_error(prefix + "not a folder");
  const fs::path root = fs::path(folder).lexically_normal();
  std::vector<std::string> direct = matching_files(root, extensions);
  if (!direct.empty()) {
    const std::string name = (root.has_filename() ? root : root.parent_path()).filename().string();
    return {{name, direct, true}};
  }
  std::vector<FileSequence> sequences;
  for (const fs::directory_entry& entry : fs::directory_iterator(root)) {
    if (!entry.is_directory() || entry.path().filename().string().front() == '.') continue;
    std::vector<std::string> files = matching_files(entry.path(), extensions);
    if (!files.empty()) sequences.push_back({entry.path().filename().string(), files, false});
  }
  if (sequences.empty()) {
    throw std::runtime_error(prefix + "holds no " + join(extensions) +
                             " files, directly or in sub-folders");
  }
  std::sort(sequences.begin(), sequences.end(), [](const FileSequence& a, const FileSequence& b) {
    return natural_less(a.name, b.name);
  });
  return sequences;
}

cv::Mat read_disparity_file(const std::string& path) {
  const std::string extension = lower_extension(path);
  cv::Mat disparity;
  if (extension == ".pfm") {
    disparity = read_pfm(path);
  } else if (extension == ".png") {
    disparity = read_png16_disparity(path);
  } else if (extension == ".tif" || extension == ".tiff") {
    disparity = read_float_tiff(path);
  } else {
    throw std::runtime_error("disparity '" + path + "': extension must be .pfm, .png or .tiff");
  }
  if (disparity.channels() != 1) {
    throw std::runtime_error("disparity '" + path + "': must have 1 channel, has " +
                             std::to_string(disparity.channels()));
  }
  return disparity;
}

}  // namespace tistsl::stages
