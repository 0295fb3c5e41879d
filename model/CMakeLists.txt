# tistsl_model: LibTorch only (plus the header-only JSON parser for safetensors headers).
add_library(tistsl_model
  options.cpp
  blocks.cpp
  sync_batch_norm.cpp
  conv3d.cpp
  conv_transpose2d.cpp
  feature.cpp
  context_encoder.cpp
  cost_volume.cpp
  geometry.cpp
  update.cpp
  temporal_fusion.cpp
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
# torch/torch.h costs ~25 s per translation unit; one precompiled header is shared by every
# target that reuses it.
target_precompile_headers(tistsl_model PRIVATE <torch/torch.h>)
