# One GoogleTest binary per library, mirroring the source folders; a shared main reseeds the
# random generators before every test.
include(GoogleTest)

add_library(tistsl_test_paths STATIC test_paths.cpp)
target_include_directories(tistsl_test_paths PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_test_paths PUBLIC GTest::gtest)
target_compile_definitions(tistsl_test_paths PUBLIC
  TISTSL_SOURCE_DIR="${TISTSL_ROOT}" TISTSL_BINARY_DIR="${CMAKE_BINARY_DIR}")

add_library(tistsl_test_main STATIC test_main.cpp)
target_link_libraries(tistsl_test_main PUBLIC tistsl_model tistsl_test_paths)
target_precompile_headers(tistsl_test_main REUSE_FROM tistsl_model)

# The data library's tests build without LibTorch, in seconds.
add_executable(tistsl_data_tests
  data_test_main.cpp
  # io/
  stages/io/pfm_test.cpp
  stages/io/disparity_color_test.cpp
  stages/io/binary_file_test.cpp
  stages/io/png16_test.cpp
  stages/io/float_tiff_test.cpp
  stages/io/flo_test.cpp
  stages/io/npy_test.cpp
  stages/io/ply_test.cpp
  stages/io/real_data_test.cpp
  # geometry/
  stages/geometry/depth_test.cpp
  # video/
  # datasets/
  # synth/
  # eval/
)
target_link_libraries(tistsl_data_tests PRIVATE tistsl_data tistsl_test_paths)
gtest_discover_tests(tistsl_data_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 1200)

function(tistsl_add_test_binary name library)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${library} tistsl_test_main)
  target_precompile_headers(${name} REUSE_FROM tistsl_model)
  # The shared precompiled header is built -fPIC; an executable's default -fPIE would reject it.
  target_compile_options(${name} PRIVATE -fPIC)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 1200)
endfunction()

tistsl_add_test_binary(tistsl_model_tests tistsl_model
  model/blocks_test.cpp
  model/parity_test.cpp
  model/modes_test.cpp
  model/loss_test.cpp
  model/ema_test.cpp
  model/safetensors_test.cpp
  model/weights_test.cpp
)

tistsl_add_test_binary(tistsl_stages_tests tistsl_stages
  stages/precision_test.cpp
  stages/image_tensor_test.cpp
)

tistsl_add_test_binary(tistsl_pipeline_tests tistsl_pipeline
  pipeline/thread_budget_test.cpp
  pipeline/memory_policy_test.cpp
)

tistsl_add_test_binary(tistsl_tools_tests tistsl_cli
  tools/predict_command_test.cpp
  tools/bench_model_test.cpp
)
target_compile_definitions(tistsl_tools_tests PRIVATE TISTSL_EXECUTABLE="$<TARGET_FILE:tistsl>")
target_link_libraries(tistsl_tools_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(tistsl_tools_tests tistsl)

find_package(Python3 COMPONENTS Interpreter)
add_test(NAME ConvertIgevCheckpoint.RoundTrip
  COMMAND /usr/bin/python3 ${TISTSL_ROOT}/tests/tools/convert_igev_checkpoint_test.py
          ${TISTSL_ROOT}/tools/convert_igev_checkpoint.py $<TARGET_FILE:tistsl>)
set_tests_properties(ConvertIgevCheckpoint.RoundTrip PROPERTIES TIMEOUT 300)
