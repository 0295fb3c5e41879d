// NumPy `.npy` files (format versions 1.0, 2.0 and 3.0) holding little-endian, C-order arrays of
// float32, float64, uint8, uint16 or int32.
//
// The header is the Python dict literal NumPy writes, for example
// `{'descr': '<f4', 'fortran_order': False, 'shape': (375, 450), }`, padded with spaces and ended
// by '\n' so that the data starts at a multiple of 64 bytes. write_npy reproduces numpy.save's
// bytes exactly, growth padding included. All functions are thread-safe for distinct paths.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace tistsl::stages {

// An n-dimensional array as a .npy file stores it.
struct NpyArray {
  std::vector<int64_t> shape;  // one entry per axis; empty for a 0-d array (one element)
  int depth = CV_32F;          // element type: CV_8U, CV_16U, CV_32S, CV_32F or CV_64F
  std::vector<char> data;      // the elements in C order (last axis fastest), host byte order

  // The product of the shape (1 for a 0-d array).
  int64_t element_count() const;
};

// Reads a .npy file. Throws std::runtime_error naming the file and the rule on a bad magic or
// version, a malformed header, an unsupported dtype (big-endian ones named as such),
// fortran_order True, truncated data or trailing bytes.
NpyArray read_npy(const std::string& path);

// The same as read_npy on the bytes of a .npy file held in memory; `name` (the file's path or any
// label) names the input in the errors, which are read_npy's.
NpyArray parse_npy(std::string_view bytes, const std::string& name);

// Writes `array` as numpy.save would (version 1.0 unless the header needs 2.0), atomically
// (temporary file in the same directory, then rename). Throws std::invalid_argument for an
// unsupported depth, a negative axis or data whose size does not match the shape,
// std::runtime_error naming the file when it cannot be written.
void write_npy(const std::string& path, const NpyArray& array);

// Arrays of 1 to 3 axes as matrices, copied: (N) -> 1 x N, (H, W) -> H x W with one channel,
// (H, W, C) -> H x W with C channels (C <= CV_CN_MAX). Throws std::invalid_argument for another
// number of axes, more channels, or axes beyond the int range.
cv::Mat npy_to_mat(const NpyArray& array);

// A matrix as an array, copied: one channel -> (H, W), C channels -> (H, W, C). Throws
// std::invalid_argument for an empty matrix or an unsupported depth.
NpyArray mat_to_npy(const cv::Mat& image);

// read_npy + npy_to_mat; an array that has no matrix form is a std::runtime_error naming the file.
cv::Mat read_npy_mat(const std::string& path);

// mat_to_npy + write_npy.
void write_npy(const std::string& path, const cv::Mat& image);

}  // namespace tistsl::stages
