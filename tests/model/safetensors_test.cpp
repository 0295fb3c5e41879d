#include "model/safetensors.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/test_paths.h"

namespace tistsl::model {
namespace {

namespace fs = std::filesystem;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string little_endian_u64(std::uint64_t value) {
  std::string bytes(8, '\0');
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((value >> (8 * i)) & 0xff);
  return bytes;
}

// A file made of a declared header length, header text and data bytes, in a fresh scratch dir.
std::string write_raw(const std::string& header, const std::string& data,
                      std::uint64_t declared_length) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/bad.safetensors";
  write_bytes(path, little_endian_u64(declared_length) + header + data);
  return path;
}

std::string write_raw(const std::string& header, const std::string& data = "") {
  return write_raw(header, data, header.size());
}

// Reading `path` must throw a one-line std::runtime_error naming the file and `rule`.
void expect_read_error(const std::string& path, const std::string& rule) {
  try {
    read_safetensors(path);
    ADD_FAILURE() << "reading '" << path << "' did not throw";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'" + path + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(rule), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

std::vector<std::pair<std::string, torch::Tensor>> every_dtype() {
  return {
      {"f64", torch::randn({2, 3}, torch::kFloat64)},
      {"f32", torch::randn({4})},
      {"f16", torch::randn({3, 1}).to(torch::kFloat16)},
      {"bf16", torch::randn({5}).to(torch::kBFloat16)},
      {"i64", torch::arange(-3, 3, torch::kInt64).reshape({2, 3})},
      {"i32", torch::randint(-1000, 1000, {7}, torch::kInt32)},
      {"i16", torch::randint(-300, 300, {2, 2}, torch::kInt16)},
      {"i8", torch::randint(-128, 127, {3}, torch::kInt8)},
      {"u8", torch::randint(0, 255, {1, 2, 3}, torch::kUInt8)},
      {"bool", torch::rand({2, 2}) > 0.5},
      {"scalar", torch::tensor(3.5)},
      {"empty", torch::zeros({0, 3})},
      {"empty_i64", torch::zeros({0}, torch::kInt64)},
      {"transposed", torch::randn({3, 4}).t()},
  };
}

TEST(Safetensors, RoundTripKeepsDtypesShapesValuesAndMetadata) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/all.safetensors";
  const auto tensors = every_dtype();
  const std::map<std::string, std::string> metadata = {{"source", "test"}, {"blank", ""}};
  write_safetensors(path, tensors, metadata);
  const SafetensorsFile file = read_safetensors(path);
  EXPECT_EQ(file.metadata, metadata);
  ASSERT_EQ(file.tensors.size(), tensors.size());
  for (const auto& [name, expected] : tensors) {
    ASSERT_EQ(file.tensors.count(name), 1u) << name;
    const torch::Tensor& got = file.tensors.at(name);
    EXPECT_EQ(got.scalar_type(), expected.scalar_type()) << name;
    EXPECT_EQ(got.sizes(), expected.sizes()) << name;
    EXPECT_TRUE(got.is_contiguous()) << name;
    EXPECT_TRUE(torch::equal(got, expected)) << name;
  }
}

TEST(Safetensors, WritesPaddedHeaderFollowedByGaplessData) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/layout.safetensors";
  const auto tensors = every_dtype();
  write_safetensors(path, tensors);
  const std::string bytes = read_bytes(path);
  ASSERT_GE(bytes.size(), 8u);
  std::uint64_t header_length = 0;
  for (int i = 0; i < 8; ++i) {
    header_length |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  }
  EXPECT_EQ(header_length % 8, 0u);
  EXPECT_EQ(bytes[8], '{');
  EXPECT_EQ(bytes.find("__metadata__"), std::string::npos);
  std::uint64_t data_bytes = 0;
  for (const auto& [name, tensor] : tensors) data_bytes += tensor.nbytes();
  EXPECT_EQ(bytes.size(), 8 + header_length + data_bytes);
}

TEST(Safetensors, ReadsUnpaddedHeaderWithOffsetsOutOfOrder) {
  const std::string header = R"({"b":{"dtype":"I32","shape":[2],"data_offsets":[0,8]},)"
                             R"("a":{"dtype":"U8","shape":[],"data_offsets":[8,9]}})";
  const std::string data("\x01\x00\x00\x00\xfe\xff\xff\xff\x07", 9);
  const SafetensorsFile file = read_safetensors(write_raw(header, data));
  ASSERT_EQ(file.tensors.size(), 2u);
  EXPECT_TRUE(torch::equal(file.tensors.at("b"), torch::tensor({1, -2}, torch::kInt32)));
  EXPECT_EQ(file.tensors.at("a").dim(), 0);
  EXPECT_EQ(file.tensors.at("a").item<std::uint8_t>(), 7);
  EXPECT_TRUE(file.metadata.empty());
}

TEST(Safetensors, ParsesBytesInMemoryAsTheFileReaderDoes) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/all.safetensors";
  write_safetensors(path, every_dtype(), {{"epoch", "3"}});
  const SafetensorsFile from_file = read_safetensors(path);
  const SafetensorsFile from_bytes = parse_safetensors(read_bytes(path), "in-memory weights");
  EXPECT_EQ(from_bytes.metadata, from_file.metadata);
  ASSERT_EQ(from_bytes.tensors.size(), from_file.tensors.size());
  for (const auto& [name, tensor] : from_file.tensors) {
    EXPECT_TRUE(torch::equal(from_bytes.tensors.at(name), tensor)) << name;
  }
}

TEST(Safetensors, ParseNamesTheInputAndStaysInsideTheBytes) {
  const std::string header = R"({"w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})";
  const std::string bytes = little_endian_u64(header.size()) + header + std::string(8, '\0');
  try {
    parse_safetensors(bytes, "weights in memory");
    ADD_FAILURE() << "a cut data buffer was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "safetensors 'weights in memory': tensor 'w': ends at byte 16 beyond the data "
                 "buffer (8 bytes)");
  }
}

TEST(Safetensors, ReadsSharedIgevFixture) {
  TISTSL_REQUIRE_SHARED(shared);
  const SafetensorsFile file =
      read_safetensors(shared + "/fixtures/igev_parity/weights.safetensors");
  EXPECT_EQ(file.tensors.size(), 661u);
  for (const auto& [name, tensor] : file.tensors) EXPECT_EQ(tensor.scalar_type(), torch::kFloat32);
  const torch::Tensor& conv1 = file.tensors.at("cnet.conv1.weight");
  EXPECT_EQ(conv1.sizes(), torch::IntArrayRef({64, 3, 7, 7}));
  EXPECT_TRUE(torch::isfinite(conv1).all().item<bool>());
  EXPECT_EQ(file.metadata.at("max_disp"), "192");
}

TEST(Safetensors, RejectsMissingFile) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/absent.safetensors";
  expect_read_error(path, "no such file");
}

TEST(Safetensors, RejectsFileShorterThanTheHeaderLength) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/short.safetensors";
  write_bytes(path, std::string("\x10\x00\x00\x00\x00", 5));
  expect_read_error(path, "file is 5 bytes, shorter than the 8-byte header length");
}

TEST(Safetensors, RejectsHeaderLengthBeyondTheFile) {
  const std::string path = write_raw("{}", "", 1000000000000ull);
  expect_read_error(path, "header length 1000000000000 exceeds file size 10");
}

TEST(Safetensors, RejectsHeaderThatIsNotJson) {
  expect_read_error(write_raw("{garbage"), "header is not valid JSON");
}

// Found by fuzz_safetensors: nlohmann::json reports a number beyond the double range as
// json::out_of_range, not json::parse_error, and that exception escaped the reader.
TEST(Safetensors, RejectsHeaderNumberBeyondTheDoubleRange) {
  expect_read_error(write_raw(R"({"w":1e400})"), "header is not valid JSON (number overflow");
  const std::string bytes = little_endian_u64(11) + R"({"w":1e400})";
  EXPECT_THROW(parse_safetensors(bytes, "fuzz.safetensors"), std::runtime_error);
}

TEST(Safetensors, RejectsHeaderThatIsNotAnObject) {
  expect_read_error(write_raw("[1,2,3]"), "header is not a JSON object");
}

TEST(Safetensors, RejectsEntryWithoutARequiredField) {
  const std::string dtype = R"("dtype":"F32")", shape = R"("shape":[1])",
                    offsets = R"("data_offsets":[0,4])";
  const std::string data(4, '\0');
  expect_read_error(write_raw("{\"a\":{" + shape + "," + offsets + "}}", data),
                    "tensor 'a': missing \"dtype\"");
  expect_read_error(write_raw("{\"a\":{" + dtype + "," + offsets + "}}", data),
                    "tensor 'a': missing \"shape\"");
  expect_read_error(write_raw("{\"a\":{" + dtype + "," + shape + "}}", data),
                    "tensor 'a': missing \"data_offsets\"");
}

TEST(Safetensors, RejectsUnknownDtype) {
  const std::string header = R"({"a":{"dtype":"F33","shape":[1],"data_offsets":[0,4]}})";
  expect_read_error(write_raw(header, std::string(4, '\0')), "tensor 'a': unknown dtype \"F33\"");
}

TEST(Safetensors, RejectsNegativeDimension) {
  const std::string header = R"({"a":{"dtype":"F32","shape":[2,-3],"data_offsets":[0,4]}})";
  expect_read_error(write_raw(header, std::string(4, '\0')),
                    "tensor 'a': shape [2,-3] holds a negative or non-integer dimension");
}

TEST(Safetensors, RejectsReversedOffsets) {
  const std::string header = R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})";
  expect_read_error(write_raw(header, std::string(8, '\0')),
                    "tensor 'a': data_offsets [8,0] are not two non-negative integers");
}

TEST(Safetensors, RejectsOffsetsInconsistentWithShape) {
  const std::string header = R"({"a.weight":{"dtype":"F32","shape":[3,3],"data_offsets":[0,100]}})";
  expect_read_error(write_raw(header, std::string(100, '\0')),
                    "tensor 'a.weight': data_offsets [0,100] do not match shape [3,3] of F32 "
                    "(36 bytes)");
}

TEST(Safetensors, RejectsShapeWhoseByteCountOverflows) {
  const std::string header =
      R"({"a":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,0]}})";
  expect_read_error(write_raw(header),
                    "tensor 'a': shape [4294967296,4294967296] of F32 exceeds 2^63 bytes");
}

TEST(Safetensors, RejectsOffsetsPastTheDataBuffer) {
  const std::string header = R"({"a":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})";
  expect_read_error(write_raw(header, std::string(8, '\0')),
                    "tensor 'a': ends at byte 16 beyond the data buffer (8 bytes)");
}

TEST(Safetensors, RejectsNonStringMetadata) {
  expect_read_error(write_raw(R"({"__metadata__":{"epoch":3}})"),
                    "\"__metadata__\" value of 'epoch' is not a string");
}

TEST(Safetensors, RejectsBoolByteOtherThanZeroOrOne) {
  const std::string header = R"({"mask":{"dtype":"BOOL","shape":[2],"data_offsets":[0,2]}})";
  expect_read_error(write_raw(header, std::string("\x01\x02", 2)),
                    "tensor 'mask': BOOL data holds a byte other than 0 or 1");
}

TEST(Safetensors, RejectsFileCutInTheData) {
  const std::string dir = tistsl::testing::scratch_dir("safetensors");
  write_safetensors(dir + "/whole.safetensors", {{"w", torch::randn({16})}});
  const std::string bytes = read_bytes(dir + "/whole.safetensors");
  const std::string path = dir + "/cut.safetensors";
  write_bytes(path, bytes.substr(0, bytes.size() - 10));
  expect_read_error(path, "tensor 'w': ends at byte 64 beyond the data buffer (54 bytes)");
}

TEST(Safetensors, WriteReplacesAnExistingFileAndLeavesNoTemporary) {
  const std::string dir = tistsl::testing::scratch_dir("safetensors");
  const std::string path = dir + "/w.safetensors";
  write_safetensors(path, {{"old", torch::ones({3})}});
  write_safetensors(path, {{"new", torch::zeros({2})}}, {{"k", "v"}});
  const SafetensorsFile file = read_safetensors(path);
  EXPECT_EQ(file.tensors.count("old"), 0u);
  EXPECT_TRUE(torch::equal(file.tensors.at("new"), torch::zeros({2})));
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  EXPECT_EQ(names, std::vector<std::string>{"w.safetensors"});
}

TEST(Safetensors, WriteIntoMissingDirectoryNamesTheFile) {
  const std::string dir = tistsl::testing::scratch_dir("safetensors");
  const std::string path = dir + "/absent/w.safetensors";
  try {
    write_safetensors(path, {{"a", torch::ones({1})}});
    ADD_FAILURE() << "writing into a missing directory did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'" + path + "'"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(Safetensors, WriteRejectsBadNamesAndDtypes) {
  const std::string path = tistsl::testing::scratch_dir("safetensors") + "/w.safetensors";
  const torch::Tensor t = torch::ones({2});
  EXPECT_THROW(write_safetensors(path, {{"a", t}, {"a", t}}), std::invalid_argument);
  EXPECT_THROW(write_safetensors(path, {{"__metadata__", t}}), std::invalid_argument);
  EXPECT_THROW(write_safetensors(path, {{"a", torch::Tensor()}}), std::invalid_argument);
  EXPECT_THROW(write_safetensors(path, {{"c", torch::ones({2}, torch::kComplexFloat)}}),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace tistsl::model
