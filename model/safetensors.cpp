#include "model/safetensors.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace tistsl::model {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::uint64_t kMaxBytes = std::numeric_limits<std::int64_t>::max();
constexpr std::size_t kHeaderAlignment = 8;

struct Dtype {
  const char* name;
  torch::ScalarType type;
};

constexpr std::array<Dtype, 10> kDtypes = {{
    {"F64", torch::kFloat64},
    {"F32", torch::kFloat32},
    {"F16", torch::kFloat16},
    {"BF16", torch::kBFloat16},
    {"I64", torch::kInt64},
    {"I32", torch::kInt32},
    {"I16", torch::kInt16},
    {"I8", torch::kInt8},
    {"U8", torch::kUInt8},
    {"BOOL", torch::kBool},
}};

std::optional<torch::ScalarType> dtype_from_name(const std::string& name) {
  for (const Dtype& d : kDtypes) {
    if (name == d.name) return d.type;
  }
  return std::nullopt;
}

const char* dtype_name(torch::ScalarType type) {
  for (const Dtype& d : kDtypes) {
    if (type == d.type) return d.name;
  }
  return nullptr;
}

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error("safetensors '" + path + "': " + rule);
}

std::string shape_string(const std::vector<std::int64_t>& shape) {
  std::ostringstream out;
  out << '[';
  for (std::size_t i = 0; i < shape.size(); ++i) out << (i ? "," : "") << shape[i];
  out << ']';
  return out.str();
}

// One header entry, validated against the size of the data buffer.
struct Entry {
  std::string name;
  torch::ScalarType type;
  std::vector<std::int64_t> shape;
  std::uint64_t begin = 0;
  std::uint64_t end = 0;
};

// `value` for an error message: scalars and flat short arrays as JSON, anything else by kind
// (dumping is recursive, so a deeply nested value is never dumped).
std::string brief(const json& value) {
  const bool flat =
      value.is_primitive() ||
      (value.is_array() && value.size() <= 8 &&
       std::all_of(value.begin(), value.end(), [](const json& v) { return v.is_primitive(); }));
  if (!flat) return value.is_array() ? "an array" : "an object";
  const std::string text = value.dump();
  return text.size() <= 80 ? text : text.substr(0, 80) + "...";
}

// A non-negative integer that fits int64, or nullopt.
std::optional<std::uint64_t> as_count(const json& value) {
  if (value.is_number_unsigned()) {
    const auto v = value.get<std::uint64_t>();
    if (v <= kMaxBytes) return v;
  } else if (value.is_number_integer() && value.get<std::int64_t>() >= 0) {
    return static_cast<std::uint64_t>(value.get<std::int64_t>());
  }
  return std::nullopt;
}

// The byte count of `shape` of `type`, or nullopt when it exceeds int64.
std::optional<std::uint64_t> byte_count(const std::vector<std::int64_t>& shape,
                                        torch::ScalarType type) {
  std::uint64_t bytes = c10::elementSize(type);
  for (const std::int64_t d : shape) {
    const auto dim = static_cast<std::uint64_t>(d);
    if (dim != 0 && bytes > kMaxBytes / dim) return std::nullopt;
    bytes *= dim;
  }
  return bytes;
}

// Parses one header entry and checks it against the size of the data buffer.
class EntryParser {
 public:
  EntryParser(const std::string& path, const std::string& name) : path_(path), name_(name) {}

  Entry parse(const json& entry, std::uint64_t buffer_size) const {
    if (!entry.is_object()) reject("entry is not a JSON object");
    Entry e{name_, parse_dtype(field(entry, "dtype")), parse_shape(field(entry, "shape"))};
    parse_offsets(field(entry, "data_offsets"), &e);
    const auto bytes = byte_count(e.shape, e.type);
    const std::string of_shape = "shape " + shape_string(e.shape) + " of " + dtype_name(e.type);
    if (!bytes) reject(of_shape + " exceeds 2^63 bytes");
    if (e.end - e.begin != *bytes) {
      reject("data_offsets [" + std::to_string(e.begin) + "," + std::to_string(e.end) +
             "] do not match " + of_shape + " (" + std::to_string(*bytes) + " bytes)");
    }
    if (e.end > buffer_size) {
      reject("ends at byte " + std::to_string(e.end) + " beyond the data buffer (" +
             std::to_string(buffer_size) + " bytes)");
    }
    return e;
  }

 private:
  [[noreturn]] void reject(const std::string& rule) const {
    fail(path_, "tensor '" + name_ + "': " + rule);
  }

  const json& field(const json& entry, const char* key) const {
    const auto it = entry.find(key);
    if (it == entry.end()) reject(std::string("missing \"") + key + "\"");
    return *it;
  }

  torch::ScalarType parse_dtype(const json& value) const {
    const auto type = value.is_string() ? dtype_from_name(value.get<std::string>()) : std::nullopt;
    if (!type) reject("unknown dtype " + brief(value));
    return *type;
  }

  std::vector<std::int64_t> parse_shape(const json& value) const {
    if (!value.is_array()) reject("shape " + brief(value) + " is not an array");
    std::vector<std::int64_t> shape;
    for (const json& dim : value) {
      const auto d = as_count(dim);
      if (!d) reject("shape " + brief(value) + " holds a negative or non-integer dimension");
      shape.push_back(static_cast<std::int64_t>(*d));
    }
    return shape;
  }

  void parse_offsets(const json& value, Entry* e) const {
    const auto begin = value.is_array() && value.size() == 2 ? as_count(value[0]) : std::nullopt;
    const auto end = begin ? as_count(value[1]) : std::nullopt;
    if (!end || *begin > *end) {
      reject("data_offsets " + brief(value) + " are not two non-negative integers [begin,end]");
    }
    e->begin = *begin;
    e->end = *end;
  }

  const std::string& path_;
  const std::string& name_;
};

std::map<std::string, std::string> parse_metadata(const std::string& path, const json& value) {
  if (!value.is_object()) fail(path, "\"__metadata__\" is not a JSON object");
  std::map<std::string, std::string> metadata;
  for (const auto& [key, v] : value.items()) {
    if (!v.is_string()) fail(path, "\"__metadata__\" value of '" + key + "' is not a string");
    metadata[key] = v.get<std::string>();
  }
  return metadata;
}

// Copies `size` bytes at `offset` of the input (a file or a buffer) to `dst`; false when the input
// ends first or cannot be read.
using ReadAt = std::function<bool(std::uint64_t offset, char* dst, std::uint64_t size)>;

// Reads the 8-byte length and the JSON header of an input of `input_size` bytes.
json read_header(const std::string& path, const ReadAt& read_at, std::uint64_t input_size,
                 std::uint64_t* header_size) {
  if (input_size < 8) {
    fail(path,
         "file is " + std::to_string(input_size) + " bytes, shorter than the 8-byte header length");
  }
  std::array<unsigned char, 8> raw{};
  if (!read_at(0, reinterpret_cast<char*>(raw.data()), raw.size())) {
    fail(path, "cannot read the header length");
  }
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) n |= static_cast<std::uint64_t>(raw[i]) << (8 * i);
  if (n > input_size - 8) {
    fail(path,
         "header length " + std::to_string(n) + " exceeds file size " + std::to_string(input_size));
  }
  std::string text(n, '\0');
  if (!read_at(8, text.data(), n)) fail(path, "cannot read the header");
  *header_size = n;
  try {
    json header = json::parse(text);
    if (!header.is_object()) fail(path, "header is not a JSON object");
    return header;
  } catch (const json::parse_error& e) {
    fail(path, "header is not valid JSON (error at byte " + std::to_string(e.byte) + ")");
  } catch (const json::out_of_range&) {
    // nlohmann::json reports a number beyond the double range (1e400) this way.
    fail(path, "header is not valid JSON (number overflow)");
  }
}

torch::Tensor read_tensor(const std::string& path, const ReadAt& read_at, std::uint64_t data_start,
                          const Entry& e) {
  torch::Tensor t = torch::empty(e.shape, torch::TensorOptions().dtype(e.type));
  const std::uint64_t bytes = e.end - e.begin;
  if (bytes == 0) return t;
  if (!read_at(data_start + e.begin, static_cast<char*>(t.data_ptr()), bytes)) {
    fail(path, "tensor '" + e.name + "': cannot read its " + std::to_string(bytes) + " bytes");
  }
  if (e.type == torch::kBool) {
    const auto* p = static_cast<const unsigned char*>(t.data_ptr());
    if (std::any_of(p, p + bytes, [](unsigned char b) { return b > 1; })) {
      fail(path, "tensor '" + e.name + "': BOOL data holds a byte other than 0 or 1");
    }
  }
  return t;
}

// Parses the header and reads every tensor of an input of `input_size` bytes.
SafetensorsFile read_input(const std::string& path, const ReadAt& read_at,
                           std::uint64_t input_size) {
  std::uint64_t header_size = 0;
  const json header = read_header(path, read_at, input_size, &header_size);
  const std::uint64_t data_start = 8 + header_size;
  SafetensorsFile file;
  for (const auto& [name, value] : header.items()) {
    if (name == "__metadata__") {
      file.metadata = parse_metadata(path, value);
      continue;
    }
    const Entry e = EntryParser(path, name).parse(value, input_size - data_start);
    file.tensors[name] = read_tensor(path, read_at, data_start, e);
  }
  return file;
}

}  // namespace

SafetensorsFile read_safetensors(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "no such file");
  if (!fs::is_regular_file(path, ec)) fail(path, "not a regular file");
  const std::uint64_t file_size = fs::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) fail(path, "cannot open the file");
  const ReadAt read_at = [&in](std::uint64_t offset, char* dst, std::uint64_t size) {
    in.seekg(static_cast<std::streamoff>(offset));
    return static_cast<bool>(in.read(dst, static_cast<std::streamsize>(size)));
  };
  return read_input(path, read_at, file_size);
}

SafetensorsFile parse_safetensors(std::string_view bytes, const std::string& name) {
  const ReadAt read_at = [bytes](std::uint64_t offset, char* dst, std::uint64_t size) {
    if (offset > bytes.size() || size > bytes.size() - offset) return false;
    std::memcpy(dst, bytes.data() + offset, size);
    return true;
  };
  return read_input(name, read_at, bytes.size());
}

namespace {

struct Prepared {
  std::string name;
  torch::Tensor tensor;  // CPU, contiguous
};

// Validates names and dtypes; returns CPU contiguous copies, widest dtype first, then by name.
std::vector<Prepared> prepare(const std::string& path,
                              const std::vector<std::pair<std::string, torch::Tensor>>& tensors) {
  std::vector<Prepared> out;
  std::set<std::string> seen;
  for (const auto& [name, tensor] : tensors) {
    const std::string where = "safetensors '" + path + "': tensor '" + name + "'";
    if (name == "__metadata__") throw std::invalid_argument(where + ": the name is reserved");
    if (!seen.insert(name).second) throw std::invalid_argument(where + ": duplicate name");
    if (!tensor.defined()) throw std::invalid_argument(where + ": undefined tensor");
    if (!dtype_name(tensor.scalar_type())) {
      throw std::invalid_argument(where + ": unsupported dtype " +
                                  std::string(c10::toString(tensor.scalar_type())));
    }
    out.push_back({name, tensor.detach().to(torch::kCPU).contiguous()});
  }
  std::stable_sort(out.begin(), out.end(), [](const Prepared& a, const Prepared& b) {
    const auto wa = a.tensor.element_size(), wb = b.tensor.element_size();
    return wa != wb ? wa > wb : a.name < b.name;
  });
  return out;
}

// The JSON header padded with spaces to a multiple of 8 bytes.
std::string header_text(const std::string& path, const std::vector<Prepared>& tensors,
                        const std::map<std::string, std::string>& metadata) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::uint64_t offset = 0;
  for (const Prepared& p : tensors) {
    const auto bytes = static_cast<std::uint64_t>(p.tensor.nbytes());
    header[p.name] = {{"dtype", dtype_name(p.tensor.scalar_type())},
                      {"shape", p.tensor.sizes().vec()},
                      {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text;
  try {
    text = header.dump();
  } catch (const nlohmann::ordered_json::exception&) {
    throw std::invalid_argument("safetensors '" + path +
                                "': a name or metadata entry is not UTF-8");
  }
  text.append((kHeaderAlignment - text.size() % kHeaderAlignment) % kHeaderAlignment, ' ');
  return text;
}

void write_file(const std::string& target, const std::string& tmp, const std::string& header,
                const std::vector<Prepared>& tensors) {
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) fail(target, "cannot create '" + tmp + "': " + std::strerror(errno));
  std::array<char, 8> length{};
  for (std::size_t i = 0; i < length.size(); ++i) {
    length[i] = static_cast<char>((static_cast<std::uint64_t>(header.size()) >> (8 * i)) & 0xff);
  }
  out.write(length.data(), length.size());
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (const Prepared& p : tensors) {
    if (p.tensor.nbytes() == 0) continue;
    out.write(static_cast<const char*>(p.tensor.data_ptr()),
              static_cast<std::streamsize>(p.tensor.nbytes()));
  }
  out.close();
  if (!out) fail(target, "cannot write '" + tmp + "'");
}

}  // namespace

void write_safetensors(const std::string& path,
                       const std::vector<std::pair<std::string, torch::Tensor>>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  const std::vector<Prepared> prepared = prepare(path, tensors);
  const std::string header = header_text(path, prepared, metadata);
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  try {
    write_file(path, tmp, header, prepared);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) fail(path, "cannot rename '" + tmp + "' over it: " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

}  // namespace tistsl::model
