# tistsl_model: LibTorch only (plus the header-only JSON parser for safetensors headers).
add_library(tistsl_model
  options.cpp
  blocks.cpp
  sync_batch_norm.cpp
  conv2d.cpp
  direct_conv.cpp
  conv3d.cpp
  conv_transpose2d.cpp
  feature.cpp
  context_encoder.cpp
  cost_volume.cpp
  geometry.cpp
  update.cpp
  temporal_fusion.cpp
  fusion_kernels.cpp
  upsample.cpp
  tis_stereo.cpp
  loss.cpp
  ema.cpp
  safetensors.cpp
  weights.cpp
  weight_storage.cpp
)
target_include_directories(tistsl_model PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_model PUBLIC ${TORCH_LIBRARIES} PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(tistsl_model PUBLIC ${TORCH_CXX_FLAGS})
# oneDNN's own headers (libdnnl-dev, the library LibTorch already runs on) give the Winograd
# convolutions of conv2d.cpp; without them conv2d.cpp is LibTorch's convolution. Off by default
# in a build against a LibTorch outside /usr (-DTorch_DIR=..., the official one bundles its own
# oneDNN).
set(tistsl_onednn_default ON)
if(Torch_DIR AND NOT Torch_DIR MATCHES "^/usr/")
  set(tistsl_onednn_default OFF)
endif()
option(TISTSL_ONEDNN "Winograd convolutions through the system oneDNN" ${tistsl_onednn_default})
if(TISTSL_ONEDNN)
  find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp)
  find_library(DNNL_LIBRARY dnnl)
endif()
# The switch is a generated header, not a compile definition: a definition on tistsl_model would
# invalidate the precompiled header the other targets reuse from it.
if(TISTSL_ONEDNN AND DNNL_INCLUDE_DIR AND DNNL_LIBRARY)
  set(TISTSL_HAVE_ONEDNN 1)
  target_include_directories(tistsl_model PRIVATE ${DNNL_INCLUDE_DIR})
  target_link_libraries(tistsl_model PRIVATE ${DNNL_LIBRARY})
  message(STATUS "tistsl: Winograd convolutions through ${DNNL_LIBRARY}")
else()
  set(TISTSL_HAVE_ONEDNN 0)
  message(STATUS "tistsl: no oneDNN headers (libdnnl-dev): LibTorch's convolutions only")
endif()
configure_file(onednn_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/model/onednn_config.h)
target_include_directories(tistsl_model PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# torch/torch.h costs ~25 s per translation unit; one precompiled header is shared by every
# target that reuses it.
target_precompile_headers(tistsl_model PRIVATE <torch/torch.h>)
