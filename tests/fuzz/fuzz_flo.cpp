// libFuzzer target for the Middlebury .flo reader (stages/io/flo.h): parse_flo on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "stages/io/flo.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const cv::Mat flow = tistsl::stages::parse_flo(bytes, "fuzz.flo");
    FUZZ_CHECK(flow.type() == CV_32FC2);
    FUZZ_CHECK(flow.rows >= 1 && flow.cols >= 1);
    FUZZ_CHECK(12 + flow.total() * 8 == size);
  } catch (const std::runtime_error&) {
    // Rejected, as documented for malformed bytes.
  } catch (const std::exception& e) {
    tistsl::fuzz::undocumented_exception(e);
  }
  return 0;
}
