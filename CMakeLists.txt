cmake_minimum_required(VERSION 3.18)
project(tistsl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(TISTSL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TISTSL_BUILD_FUZZERS "Build the libFuzzer targets of the file readers (clang only)" OFF)

# LibTorch: Debian's CPU build by default; pass -DTorch_DIR=... for the official CUDA build.
find_package(Torch REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# Includes are rooted at the repository: #include "model/tis_stereo.h".
set(TISTSL_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(model)
add_subdirectory(stages)
add_subdirectory(pipeline)
add_subdirectory(tools)

if(TISTSL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(TISTSL_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
