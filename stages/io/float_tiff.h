// 32-bit float TIFF images with 1 or 3 channels (SCARED ground truth: disparity, XYZ point maps).
//
// Read and written through OpenCV's TIFF codec. Channel order, as OpenCV 4.6 does it: a 3-channel
// file is taken to hold RGB samples and the matrix is BGR, so channels are reversed both ways.
// A file whose samples are X, Y, Z (SCARED's `left_depth_map.tiff`, written by tifffile) therefore
// reads as channel 0 = Z, 1 = Y, 2 = X; a matrix written by write_float_tiff reads back unchanged.
// Values are kept as stored, NaN and inf included: callers treat NaN as unknown.
// All functions are thread-safe for distinct paths.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace tistsl::stages {

// Reads a float32 TIFF as CV_32FC1 or CV_32FC3 (first page only). Throws std::runtime_error naming
// the file and the rule when it is missing, not a TIFF, cannot be decoded, or holds another sample
// type or channel count.
cv::Mat read_float_tiff(const std::string& path);

// Writes a CV_32FC1 or CV_32FC3 matrix as an uncompressed float32 TIFF, losslessly, atomically
// (temporary file in the same directory, then rename). Throws std::invalid_argument for another
// type or an empty matrix, std::runtime_error naming the file when it cannot be written.
void write_float_tiff(const std::string& path, const cv::Mat& image);

}  // namespace tistsl::stages
