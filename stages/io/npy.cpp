#include "stages/io/npy.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "stages/io/binary_file.h"

namespace tistsl::stages {

namespace {

const char* const kFormat = "NPY";
const std::string kMagic = "\x93NUMPY";
// numpy.lib.format: the data starts at a multiple of ARRAY_ALIGN, and the header leaves room for
// the first axis to grow to GROWTH_AXIS_MAX_DIGITS digits in place.
constexpr size_t kArrayAlign = 64;
constexpr size_t kGrowthAxisMaxDigits = 21;
// No element type is wider than 8 bytes; keeps byte counts far from overflow.
constexpr int64_t kMaxElements = INT64_MAX / 16;

struct Dtype {
  int depth;
  const char* descr;
  size_t size;
};

constexpr Dtype kDtypes[] = {
    {CV_8U, "|u1", 1},  {CV_16U, "<u2", 2}, {CV_32S, "<i4", 4},
    {CV_32F, "<f4", 4}, {CV_64F, "<f8", 8},
};

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error(std::string(kFormat) + " '" + path + "': " + rule);
}

const Dtype* find_dtype(int depth) {
  for (const Dtype& dtype : kDtypes) {
    if (dtype.depth == depth) return &dtype;
  }
  return nullptr;
}

const Dtype& dtype_of_descr(const std::string& path, const std::string& descr) {
  for (const Dtype& dtype : kDtypes) {
    if (descr == dtype.descr) return dtype;
  }
  if (descr == "<u1") return *find_dtype(CV_8U);
  if (!descr.empty() && descr[0] == '>') {
    fail(path, "big-endian dtype '" + descr + "' is not supported (save it with .astype('<" +
                   descr.substr(1) + "'))");
  }
  fail(path, "unsupported dtype '" + descr + "' (expected <f4, <f8, |u1, <u2 or <i4)");
}

// Product of the axes, or -1 when it exceeds kMaxElements or an axis is negative.
int64_t checked_product(const std::vector<int64_t>& shape) {
  int64_t count = 1;
  for (int64_t axis : shape) {
    if (axis < 0) return -1;
    if (axis != 0 && count > kMaxElements / axis) return -1;
    count *= axis;
  }
  return count;
}

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<int64_t> shape;
};

// Parses the subset of Python literal syntax that .npy headers use: one dict with string keys,
// string, bool and tuple-of-int values.
class HeaderParser {
 public:
  HeaderParser(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  Header parse() {
    Header header;
    std::set<std::string> seen;
    skip_spaces();
    expect('{');
    while (!consume('}')) {
      const std::string key = parse_string();
      if (!seen.insert(key).second) error("duplicate key '" + key + "'");
      expect(':');
      if (key == "descr") {
        header.descr = parse_string();
      } else if (key == "fortran_order") {
        header.fortran_order = parse_bool();
      } else if (key == "shape") {
        header.shape = parse_shape();
      } else {
        error("unexpected key '" + key + "'");
      }
      if (!consume(',')) {
        expect('}');
        break;
      }
    }
    skip_spaces();
    if (pos_ != text_.size()) error("unexpected text after the dict");
    if (seen.size() != 3) error("must hold the keys 'descr', 'fortran_order' and 'shape'");
    return header;
  }

 private:
  [[noreturn]] void error(const std::string& rule) { fail(path_, "bad header: " + rule); }

  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

  void skip_spaces() {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
  }

  bool consume(char c) {
    skip_spaces();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  void expect(char c) {
    if (!consume(c)) error(std::string("expected '") + c + "' at byte " + std::to_string(pos_));
  }

  std::string parse_string() {
    skip_spaces();
    if (pos_ >= text_.size() || (text_[pos_] != '\'' && text_[pos_] != '"')) {
      error("expected a quoted string at byte " + std::to_string(pos_));
    }
    const char quote = text_[pos_++];
    const size_t end = text_.find(quote, pos_);
    if (end == std::string::npos) error("unterminated string");
    const std::string value = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return value;
  }

  bool parse_bool() {
    skip_spaces();
    for (const auto& [word, value] : {std::pair{"True", true}, std::pair{"False", false}}) {
      if (text_.compare(pos_, std::strlen(word), word) == 0) {
        pos_ += std::strlen(word);
        return value;
      }
    }
    error("fortran_order must be True or False");
  }

  std::vector<int64_t> parse_shape() {
    std::vector<int64_t> shape;
    expect('(');
    while (!consume(')')) {
      shape.push_back(parse_axis());
      if (!consume(',')) {
        expect(')');
        break;
      }
    }
    return shape;
  }

  // Python 2's NumPy wrote long integers with an 'L' suffix, as in (3L, 4L).
  int64_t parse_axis() {
    skip_spaces();
    const size_t begin = pos_;
    while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    if (pos_ == begin || pos_ - begin > 18) {
      error("shape entries must be non-negative integers below 1e18");
    }
    const int64_t value = std::stoll(text_.substr(begin, pos_ - begin));
    if (pos_ < text_.size() && text_[pos_] == 'L') ++pos_;
    return value;
  }

  const std::string& path_;
  const std::string& text_;
  size_t pos_ = 0;
};

// Returns the header text and sets `data_offset` to the first data byte.
std::string header_text(const std::string& path, std::string_view bytes, size_t& data_offset) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0) {
    fail(path, "bad magic (expected '\\x93NUMPY')");
  }
  const int major = static_cast<unsigned char>(bytes[6]);
  const int minor = static_cast<unsigned char>(bytes[7]);
  if (major < 1 || major > 3 || minor != 0) {
    fail(path, "unsupported format version " + std::to_string(major) + "." + std::to_string(minor) +
                   " (expected 1.0, 2.0 or 3.0)");
  }
  const size_t length_bytes = major == 1 ? 2 : 4;
  if (bytes.size() < 8 + length_bytes) fail(path, "truncated header");
  const uint64_t length = major == 1 ? load_little_endian<uint16_t>(bytes.data() + 8)
                                     : load_little_endian<uint32_t>(bytes.data() + 8);
  const size_t begin = 8 + length_bytes;
  if (length > bytes.size() - begin) {
    fail(path, "truncated header: " + std::to_string(length) + " header bytes announced, " +
                   std::to_string(bytes.size() - begin) + " in the file");
  }
  data_offset = begin + length;
  return std::string(bytes.data() + begin, length);
}

std::string shape_repr(const std::vector<int64_t>& shape) {
  std::string repr = "(";
  for (size_t i = 0; i < shape.size(); ++i) repr += (i ? ", " : "") + std::to_string(shape[i]);
  return repr + (shape.size() == 1 ? ",)" : ")");
}

// numpy.lib.format._write_array_header and _wrap_header: the sorted dict, growth room, then spaces
// and '\n' up to the alignment (a full extra 64 when already aligned, as NumPy does).
std::string npy_preamble(const Dtype& dtype, const std::vector<int64_t>& shape) {
  std::string dict = std::string("{'descr': '") + dtype.descr +
                     "', 'fortran_order': False, 'shape': " + shape_repr(shape) + ", }";
  if (!shape.empty()) {
    dict.append(
        kGrowthAxisMaxDigits - std::min(kGrowthAxisMaxDigits, std::to_string(shape[0]).size()),
        ' ');
  }
  for (int major : {1, 2}) {
    const size_t prefix = kMagic.size() + 2 + (major == 1 ? 2 : 4);
    const size_t unpadded = dict.size() + 1;
    const size_t length = unpadded + kArrayAlign - (prefix + unpadded) % kArrayAlign;
    if (major == 1 && length > UINT16_MAX) continue;
    std::string out = kMagic + static_cast<char>(major) + '\0';
    if (major == 1) {
      append_little_endian(out, static_cast<uint16_t>(length));
    } else {
      append_little_endian(out, static_cast<uint32_t>(length));
    }
    return out + dict + std::string(length - unpadded, ' ') + '\n';
  }
  throw std::invalid_argument("write_npy: header too large");
}

}  // namespace

int64_t NpyArray::element_count() const { return checked_product(shape); }

NpyArray read_npy(const std::string& path) {
  const std::vector<char> bytes = read_binary_file(path, kFormat);
  return parse_npy(std::string_view(bytes.data(), bytes.size()), path);
}

NpyArray parse_npy(std::string_view bytes, const std::string& name) {
  size_t data_offset = 0;
  const Header header = HeaderParser(name, header_text(name, bytes, data_offset)).parse();
  const Dtype& dtype = dtype_of_descr(name, header.descr);
  if (header.fortran_order) {
    fail(name, "fortran_order True is not supported (save np.ascontiguousarray(a) instead)");
  }
  const int64_t count = checked_product(header.shape);
  if (count < 0) fail(name, "shape " + shape_repr(header.shape) + " is too large");
  const uint64_t expected = static_cast<uint64_t>(count) * dtype.size;
  const uint64_t found = bytes.size() - data_offset;
  if (found != expected) {
    fail(name, "expected " + std::to_string(expected) + " data bytes for shape " +
                   shape_repr(header.shape) + " " + dtype.descr + ", found " +
                   std::to_string(found) +
                   (found < expected ? " (truncated)" : " (trailing bytes)"));
  }
  NpyArray array;
  array.shape = header.shape;
  array.depth = dtype.depth;
  array.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(data_offset), bytes.end());
  little_endian_in_place(array.data.data(), static_cast<size_t>(count), dtype.size);
  return array;
}

void write_npy(const std::string& path, const NpyArray& array) {
  const Dtype* dtype = find_dtype(array.depth);
  if (dtype == nullptr) {
    throw std::invalid_argument("write_npy '" + path +
                                "': depth must be CV_8U, CV_16U, CV_32S, CV_32F or CV_64F");
  }
  const int64_t count = array.element_count();
  if (count < 0 || static_cast<uint64_t>(count) * dtype->size != array.data.size()) {
    throw std::invalid_argument("write_npy '" + path + "': shape " + shape_repr(array.shape) +
                                " does not match " + std::to_string(array.data.size()) +
                                " data bytes");
  }
  std::string bytes = npy_preamble(*dtype, array.shape);
  const size_t offset = bytes.size();
  bytes.append(array.data.data(), array.data.size());
  little_endian_in_place(bytes.data() + offset, static_cast<size_t>(count), dtype->size);
  write_binary_file_atomic(path, kFormat, bytes.data(), bytes.size());
}

cv::Mat npy_to_mat(const NpyArray& array) {
  const std::vector<int64_t>& shape = array.shape;
  if (shape.empty() || shape.size() > 3) {
    throw std::invalid_argument("npy_to_mat: a matrix needs 1 to 3 axes, got shape " +
                                shape_repr(shape));
  }
  const int64_t rows = shape.size() == 1 ? 1 : shape[0];
  const int64_t cols = shape.size() == 1 ? shape[0] : shape[1];
  const int64_t channels = shape.size() == 3 ? shape[2] : 1;
  if (rows > INT_MAX || cols > INT_MAX || channels < 1 || channels > CV_CN_MAX) {
    throw std::invalid_argument("npy_to_mat: shape " + shape_repr(shape) +
                                " exceeds the matrix limits (int sides, 1..512 channels)");
  }
  const Dtype* dtype = find_dtype(array.depth);
  const int64_t count = array.element_count();
  if (dtype == nullptr || count < 0 ||
      static_cast<uint64_t>(count) * dtype->size != array.data.size()) {
    throw std::invalid_argument("npy_to_mat: depth or data size does not match shape " +
                                shape_repr(shape));
  }
  cv::Mat image(static_cast<int>(rows), static_cast<int>(cols),
                CV_MAKETYPE(array.depth, static_cast<int>(channels)));
  if (!array.data.empty()) std::memcpy(image.data, array.data.data(), array.data.size());
  return image;
}

NpyArray mat_to_npy(const cv::Mat& image) {
  if (image.empty() || image.dims != 2 || find_dtype(image.depth()) == nullptr) {
    throw std::invalid_argument(
        "mat_to_npy: image must be a non-empty 2-D matrix of depth CV_8U, CV_16U, CV_32S, CV_32F "
        "or CV_64F");
  }
  NpyArray array;
  array.shape = {image.rows, image.cols};
  if (image.channels() > 1) array.shape.push_back(image.channels());
  array.depth = image.depth();
  const size_t row_bytes = image.cols * image.elemSize();
  array.data.resize(row_bytes * image.rows);
  for (int y = 0; y < image.rows; ++y) {
    std::memcpy(array.data.data() + y * row_bytes, image.ptr(y), row_bytes);
  }
  return array;
}

cv::Mat read_npy_mat(const std::string& path) {
  const NpyArray array = read_npy(path);
  try {
    return npy_to_mat(array);
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
}

void write_npy(const std::string& path, const cv::Mat& image) {
  write_npy(path, mat_to_npy(image));
}

}  // namespace tistsl::stages
