# libFuzzer targets for the file readers (-DTISTSL_BUILD_FUZZERS=ON, clang only; run them with
# tools/fuzz.sh). Each target compiles the reader sources it exercises itself, with the sanitizer
# flags, instead of linking the gcc-built libraries, so that every access the readers make is
# checked; OpenCV, LibTorch and the C++ runtime stay the system's uninstrumented builds.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TISTSL_BUILD_FUZZERS needs clang (configure with CXX=clang++), "
                      "not ${CMAKE_CXX_COMPILER_ID}")
endif()

set(TISTSL_FUZZ_FLAGS
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

# tistsl_add_fuzzer(NAME SOURCES files... [LIBRARIES libs...]): one libFuzzer executable in
# <build>/fuzz/, built by the `tistsl_fuzzers` target.
function(tistsl_add_fuzzer name)
  cmake_parse_arguments(FUZZ "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${FUZZ_SOURCES})
  target_include_directories(${name} PRIVATE ${TISTSL_ROOT})
  target_compile_options(${name} PRIVATE ${TISTSL_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${TISTSL_FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE ${FUZZ_LIBRARIES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(tistsl_fuzzers ${name})
endfunction()

add_custom_target(tistsl_fuzzers)
set(io ${TISTSL_ROOT}/stages/io)

tistsl_add_fuzzer(fuzz_pfm
  SOURCES fuzz_pfm.cpp ${io}/pfm.cpp ${io}/binary_file.cpp
  LIBRARIES ${OpenCV_LIBS})
tistsl_add_fuzzer(fuzz_flo
  SOURCES fuzz_flo.cpp ${io}/flo.cpp ${io}/binary_file.cpp
  LIBRARIES ${OpenCV_LIBS})
tistsl_add_fuzzer(fuzz_npy
  SOURCES fuzz_npy.cpp ${io}/npy.cpp ${io}/binary_file.cpp
  LIBRARIES ${OpenCV_LIBS})
# The whole reader, header and tensors: LibTorch's headers and libraries work under ASan.
tistsl_add_fuzzer(fuzz_safetensors
  SOURCES fuzz_safetensors.cpp ${TISTSL_ROOT}/model/safetensors.cpp
  LIBRARIES ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
target_compile_options(fuzz_safetensors PRIVATE ${TORCH_CXX_FLAGS})
# read_calibration takes a path: the target writes each input to a temporary .yaml file.
tistsl_add_fuzzer(fuzz_calibration
  SOURCES fuzz_calibration.cpp ${TISTSL_ROOT}/stages/geometry/calibration.cpp ${io}/binary_file.cpp
  LIBRARIES ${OpenCV_LIBS})
