# An example stage plugin, built as a loadable module. A plugin outside this repository needs
# the same three things: the repository root on its include path (for pipeline/stage_registry.h
# and stages/stage.h), OpenCV, and a shared library that exports tistsl_register_stages.
add_library(tistsl_temporal_median MODULE temporal_median.cpp)
target_include_directories(tistsl_temporal_median PRIVATE ${TISTSL_ROOT})
target_link_libraries(tistsl_temporal_median PRIVATE opencv_core)
set_target_properties(tistsl_temporal_median PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins
  CXX_VISIBILITY_PRESET hidden)
