// Image folders as frame sequences: listing in natural order. The images themselves are decoded
// by read_bgr_image (stages/io/image_file.h). All functions are stateless and thread-safe.
#pragma once

#include <string>
#include <vector>

namespace tistsl::stages {

// Natural order: digit runs compare by value, so "img2" < "img10" and "a9b" < "a10b"; equal values
// with more leading zeros come later; other characters compare as bytes.
bool natural_less(const std::string& a, const std::string& b);

// The image files of `folder` (full paths, hidden files skipped) in natural order of their names.
// Throws std::runtime_error("image folder 'X': ...") when it is missing, not a folder or holds no
// image files.
std::vector<std::string> list_image_files(const std::string& folder);

}  // namespace tistsl::stages
