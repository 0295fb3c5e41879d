// libFuzzer target for the safetensors reader (model/safetensors.h): parse_safetensors on
// arbitrary bytes, header parsing and tensor reads together.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "model/safetensors.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const tistsl::model::SafetensorsFile file =
        tistsl::model::parse_safetensors(bytes, "fuzz.safetensors");
    for (const auto& [name, tensor] : file.tensors) {
      FUZZ_CHECK(tensor.defined() && tensor.is_contiguous());
      FUZZ_CHECK(tensor.device().is_cpu());
      // Every tensor byte comes from the data buffer, after the 8-byte length and the header.
      FUZZ_CHECK(8 + static_cast<uint64_t>(tensor.nbytes()) <= size);
    }
  } catch (const std::runtime_error&) {
    // Rejected, as documented for malformed bytes.
  } catch (const std::exception& e) {
    tistsl::fuzz::undocumented_exception(e);
  }
  return 0;
}
