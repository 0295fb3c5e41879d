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
  stages/io/image_file_test.cpp
  stages/io/real_data_test.cpp
  # geometry/
  stages/geometry/depth_test.cpp
  stages/geometry/calibration_test.cpp
  stages/geometry/rectification_test.cpp
  stages/geometry/vertical_disparity_test.cpp
  stages/geometry/scared_depth_test.cpp
  # video/
  stages/video/image_sequence_test.cpp
  stages/video/video_sequence_test.cpp
  stages/video/stack_layout_test.cpp
  stages/video/stereo_directory_test.cpp
  stages/video/stereo_directory_calibration_test.cpp
  stages/video/real_video_test.cpp
  # datasets/
  stages/datasets/dataset_test.cpp
  stages/datasets/middlebury_test.cpp
  stages/datasets/kitti_test.cpp
  stages/datasets/scene_flow_test.cpp
  stages/datasets/hamlyn_test.cpp
  stages/datasets/scared_test.cpp
  stages/datasets/open_dataset_test.cpp
  stages/datasets/real_data_test.cpp
  # synth/
  stages/synth/synthetic_video_test.cpp
  stages/synth/deforming_surface_test.cpp
  stages/synth/synth_writer_test.cpp
  stages/synth/synth_realism_test.cpp
  # eval/
  stages/eval/disparity_metrics_test.cpp
  stages/eval/confidence_metrics_test.cpp
  stages/eval/codd_fixture_test.cpp
  stages/eval/dynamic_stereo_metrics_test.cpp
  stages/eval/depth_metrics_test.cpp
  stages/eval/sequence_evaluator_test.cpp
  stages/eval/significance_test.cpp
  stages/eval/comparison_test.cpp
  stages/eval/pictures_test.cpp
  stages/eval/sequence_pictures_test.cpp
  stages/eval/results_text_test.cpp
  stages/eval/report_test.cpp
  stages/eval/eval_inputs_test.cpp
  stages/eval/folder_evaluation_test.cpp
  # matchers/, post/
  stages/matchers/sgbm_matcher_test.cpp
  stages/matchers/st_cfm_test.cpp
  stages/post/post_stages_test.cpp
  stages/post/writers_test.cpp
  # training/
  stages/training/training_rng_test.cpp
  stages/training/augmentation_test.cpp
  stages/training/training_data_test.cpp
  stages/training/one_cycle_test.cpp
  stages/training/training_log_test.cpp
  stages/training/train_config_test.cpp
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
  model/fusion_kernels_test.cpp
  model/conv2d_test.cpp
  model/parity_test.cpp
  model/modes_test.cpp
  model/warm_start_test.cpp
  model/temporal_filter_test.cpp
  model/loss_test.cpp
  model/ema_test.cpp
  model/safetensors_test.cpp
  model/weights_test.cpp
  model/weight_storage_test.cpp
)

tistsl_add_test_binary(tistsl_stages_tests tistsl_stages
  stages/network/precision_test.cpp
  stages/network/image_tensor_test.cpp
  stages/network/op_profiler_test.cpp
  stages/matchers/network_matcher_test.cpp
  stages/training/training_losses_test.cpp
  stages/training/trainer_test.cpp
  stages/training/teacher_crop_test.cpp
  stages/training/checkpoint_test.cpp
  stages/training/data_parallel_test.cpp
)

tistsl_add_test_binary(tistsl_pipeline_tests tistsl_pipeline
  pipeline/thread_budget_test.cpp
  pipeline/memory_policy_test.cpp
  pipeline/stage_registry_test.cpp
  pipeline/inference_graph_test.cpp
  pipeline/plugins_test.cpp
  pipeline/fvp_streaming_test.cpp
  pipeline/v2v_training_graph_test.cpp
)
# The plugin test loads the example plugin, and a library without the entry point, by path.
add_dependencies(tistsl_pipeline_tests tistsl_temporal_median)
target_compile_definitions(tistsl_pipeline_tests PRIVATE
  TISTSL_TEMPORAL_MEDIAN_PLUGIN="$<TARGET_FILE:tistsl_temporal_median>"
  TISTSL_LIBRARY_WITHOUT_ENTRY_POINT="$<TARGET_FILE:opencv_core>")

tistsl_add_test_binary(tistsl_tools_tests tistsl_cli
  tools/predict_command_test.cpp
  tools/bench_model_test.cpp
  tools/infer_command_test.cpp
  tools/stages_command_test.cpp
  tools/bench_command_test.cpp
  tools/rectify_command_test.cpp
  tools/synth_command_test.cpp
  tools/eval_command_test.cpp
  tools/train_command_test.cpp
  tools/train_fields_test.cpp
  tools/train_distributed_test.cpp
  tools/convert_command_test.cpp
  tools/config_file_test.cpp
  tools/mini_datasets.cpp
  tools/protocol_config_test.cpp
  tools/protocol_tables_test.cpp
  tools/protocol_command_test.cpp
)
target_compile_definitions(tistsl_tools_tests PRIVATE TISTSL_EXECUTABLE="$<TARGET_FILE:tistsl>")
target_link_libraries(tistsl_tools_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(tistsl_tools_tests tistsl)
# infer and stages tests load the example plugin.
add_dependencies(tistsl_tools_tests tistsl_temporal_median)
target_compile_definitions(tistsl_tools_tests PRIVATE
  TISTSL_TEMPORAL_MEDIAN_PLUGIN="$<TARGET_FILE:tistsl_temporal_median>")

find_package(Python3 COMPONENTS Interpreter)
add_test(NAME ConvertIgevCheckpoint.RoundTrip
  COMMAND /usr/bin/python3 ${TISTSL_ROOT}/tests/tools/convert_igev_checkpoint_test.py
          ${TISTSL_ROOT}/tools/convert_igev_checkpoint.py $<TARGET_FILE:tistsl>)
set_tests_properties(ConvertIgevCheckpoint.RoundTrip PROPERTIES TIMEOUT 300)
add_test(NAME ProbeTemporalHeadroom.FilterAndBlend
  COMMAND /usr/bin/python3 ${TISTSL_ROOT}/tests/tools/probe_temporal_headroom_test.py
          ${TISTSL_ROOT}/tools/probe_temporal_headroom.py)
set_tests_properties(ProbeTemporalHeadroom.FilterAndBlend PROPERTIES TIMEOUT 120)
add_test(NAME ProbeTeacherCrop.TilesAndBands
  COMMAND /usr/bin/python3 ${TISTSL_ROOT}/tests/tools/probe_teacher_crop_test.py
          ${TISTSL_ROOT}/tools/probe_teacher_crop.py)
set_tests_properties(ProbeTeacherCrop.TilesAndBands PROPERTIES TIMEOUT 120)
