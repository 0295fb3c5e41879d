// Shared by the libFuzzer targets in this folder: how a target tells libFuzzer that it found a bug.
//
// A reader rejects malformed bytes by throwing; the targets catch the exception types the reader
// documents and, by default, any other std::exception too (OpenCV's cv::Exception, for example),
// so that a run fails only on crashes, sanitizer findings, timeouts, out-of-memory and broken
// promises about accepted inputs (FUZZ_CHECK). With TISTSL_FUZZ_STRICT=1 in the environment an
// exception of an undocumented type fails the run as well (it aborts with its type and message),
// which finds readers that leak a library's exception instead of their own one-line error.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <typeinfo>

// Aborts with the failed condition when an accepted input breaks a reader's documented promise.
#define FUZZ_CHECK(condition)                                                                 \
  do {                                                                                        \
    if (!(condition)) {                                                                       \
      std::fprintf(stderr, "%s:%d: FUZZ_CHECK failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                           \
    }                                                                                         \
  } while (false)

namespace tistsl::fuzz {

// Handles an exception of a type the reader does not document: ignored, or fatal in strict mode.
inline void undocumented_exception(const std::exception& e) {
  static const bool strict = [] {
    const char* value = std::getenv("TISTSL_FUZZ_STRICT");
    return value != nullptr && std::strcmp(value, "1") == 0;
  }();
  if (!strict) return;
  std::fprintf(stderr, "undocumented exception %s: %s\n", typeid(e).name(), e.what());
  std::abort();
}

}  // namespace tistsl::fuzz
