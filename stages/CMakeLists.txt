# tistsl_stages: plain C++ steps on top of the model, OpenCV and Eigen; knows nothing of oneTBB.
add_library(tistsl_stages
  io/pfm.cpp
  io/disparity_color.cpp
  io/binary_file.cpp
  io/png16.cpp
  io/float_tiff.cpp
  io/flo.cpp
  io/npy.cpp
  io/ply.cpp
  geometry/depth.cpp
  image_tensor.cpp
  tis_matcher.cpp
  precision.cpp
  profiling/op_profiler.cpp
)
target_include_directories(tistsl_stages PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_stages PUBLIC tistsl_model ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
target_precompile_headers(tistsl_stages REUSE_FROM tistsl_model)
