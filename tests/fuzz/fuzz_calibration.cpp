// libFuzzer target for the stereo calibration reader (stages/geometry/calibration.h):
// read_calibration on arbitrary bytes. The reader takes a path, so each input is written to one
// temporary `.yaml` file per process (in $TMPDIR), removed when the process exits normally.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "stages/geometry/calibration.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

class InputFile {
 public:
  InputFile()
      : path_((std::filesystem::temp_directory_path() /
               ("tistsl-fuzz-calibration-" + std::to_string(::getpid()) + ".yaml"))
                  .string()) {}
  ~InputFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }

  const std::string& write(const uint8_t* data, size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    FUZZ_CHECK(out.good());
    return path_;
  }

 private:
  std::string path_;
};

// What read_calibration promises about a calibration it returns.
void check_accepted(const tistsl::stages::StereoCalibration& c, const std::string& path) {
  FUZZ_CHECK(c.K1.size() == cv::Size(3, 3) && c.K2.size() == cv::Size(3, 3));
  FUZZ_CHECK(c.R.size() == cv::Size(3, 3) && c.T.size() == cv::Size(1, 3));
  FUZZ_CHECK(c.D1.rows == 1 && c.D2.rows == 1);
  FUZZ_CHECK(c.source == path);
  try {
    tistsl::stages::validate_calibration(c, path);
  } catch (const std::invalid_argument&) {
    FUZZ_CHECK(!"read_calibration returned a calibration that fails validate_calibration");
  }
  tistsl::stages::is_rectified(c);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static InputFile input;
  const std::string& path = input.write(data, size);
  try {
    check_accepted(tistsl::stages::read_calibration(path), path);
  } catch (const std::runtime_error&) {
    // Rejected, as documented for malformed files.
  } catch (const std::exception& e) {
    tistsl::fuzz::undocumented_exception(e);
  }
  return 0;
}
