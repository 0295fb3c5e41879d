# stages/ is one layer built as two libraries, so that the file formats, geometry, video sources,
# datasets, synthetic data and metrics (OpenCV only) compile in seconds without LibTorch's headers:
#   tistsl_data    OpenCV + Eigen: io/, geometry/, video/, datasets/, synth/, eval/
#   tistsl_stages  + LibTorch: the network matcher and everything that touches tensors.
add_library(tistsl_data
  # io/: file formats
  io/pfm.cpp
  io/disparity_color.cpp
  io/binary_file.cpp
  io/png16.cpp
  io/float_tiff.cpp
  io/flo.cpp
  io/npy.cpp
  io/ply.cpp
  # geometry/: depth, calibration, rectification
  geometry/depth.cpp
  # video/: stereo video directories and frames
  # datasets/: dataset adapters
  # synth/: synthetic stereo video
  # eval/: metrics and statistics
)
target_include_directories(tistsl_data PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_data PUBLIC ${OpenCV_LIBS} PRIVATE nlohmann_json::nlohmann_json)

add_library(tistsl_stages
  image_tensor.cpp
  tis_matcher.cpp
  precision.cpp
  profiling/op_profiler.cpp
)
target_include_directories(tistsl_stages PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_stages PUBLIC tistsl_model tistsl_data ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
target_precompile_headers(tistsl_stages REUSE_FROM tistsl_model)
