// libFuzzer target for the NumPy .npy reader (stages/io/npy.h): parse_npy on arbitrary bytes, then
// npy_to_mat on every array it accepts.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "stages/io/npy.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

// npy_to_mat either refuses the array (std::invalid_argument, as documented) or copies it whole.
void check_matrix(const tistsl::stages::NpyArray& array) {
  try {
    const cv::Mat image = tistsl::stages::npy_to_mat(array);
    FUZZ_CHECK(image.depth() == array.depth);
    FUZZ_CHECK(image.total() * image.elemSize() == array.data.size());
  } catch (const std::invalid_argument&) {
    // No matrix form (0 or more than 3 axes, too many channels).
  } catch (const std::exception& e) {
    tistsl::fuzz::undocumented_exception(e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  tistsl::stages::NpyArray array;
  try {
    array = tistsl::stages::parse_npy(bytes, "fuzz.npy");
  } catch (const std::runtime_error&) {
    return 0;  // Rejected, as documented for malformed bytes.
  } catch (const std::exception& e) {
    tistsl::fuzz::undocumented_exception(e);
    return 0;
  }
  const int64_t count = array.element_count();
  FUZZ_CHECK(count >= 0);
  FUZZ_CHECK(array.data.size() <= size);
  FUZZ_CHECK(static_cast<uint64_t>(count) * CV_ELEM_SIZE1(array.depth) == array.data.size());
  check_matrix(array);
  return 0;
}
