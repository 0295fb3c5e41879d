// libFuzzer target for the PFM reader (stages/io/pfm.h): parse_pfm on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "stages/io/pfm.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const cv::Mat image = tistsl::stages::parse_pfm(bytes, "fuzz.pfm");
    FUZZ_CHECK(image.type() == CV_32FC1 || image.type() == CV_32FC3);
    FUZZ_CHECK(image.isContinuous());
    // Every float comes from the input, which also holds at least "Pf 1 1 1 ".
    FUZZ_CHECK(image.total() * image.elemSize() + 9 <= size);
  } catch (const std::runtime_error&) {
    // Rejected, as documented for malformed bytes.
  } catch (const std::exception& e) {
    tistsl::fuzz::undocumented_exception(e);
  }
  return 0;
}
