# tistsl_stages: plain C++ steps on top of the model, OpenCV and Eigen; knows nothing of oneTBB.
add_library(tistsl_stages
  io/pfm.cpp
  io/disparity_color.cpp
  image_tensor.cpp
  tis_matcher.cpp
)
target_include_directories(tistsl_stages PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_stages PUBLIC tistsl_model ${OpenCV_LIBS})
target_precompile_headers(tistsl_stages REUSE_FROM tistsl_model)
