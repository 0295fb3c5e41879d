# The tistsl binary: a table of CLI11 subcommands over the pipeline layer.
add_library(tistsl_cli
  cli/predict_command.cpp
  cli/bench_model.cpp
  cli/synth_command.cpp
  cli/matcher_flags.cpp
  cli/infer_command.cpp
  cli/stages_command.cpp
  cli/bench_command.cpp
  cli/rectify_command.cpp
  cli/eval_command.cpp
  cli/train_command.cpp
  cli/train_launcher.cpp
  cli/protocol_command.cpp
  protocol/protocol_config.cpp
  protocol/config_reader.cpp
  protocol/training_config.cpp
  protocol/synthetic_config.cpp
  protocol/protocol_data.cpp
  protocol/protocol_timings.cpp
  protocol/protocol_training.cpp
  protocol/synthetic_data.cpp
  protocol/paper_tables.cpp
  protocol/synthetic_tables.cpp
  protocol/synthetic_table_text.cpp
  protocol/protocol_runner.cpp
  cli/convert_command.cpp
  cli/config_file.cpp
)
target_include_directories(tistsl_cli PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_cli PUBLIC tistsl_pipeline CLI11::CLI11 PRIVATE nlohmann_json::nlohmann_json)
target_precompile_headers(tistsl_cli REUSE_FROM tistsl_model)
# infer and bench find the embedded sample (data/sample_video) and ../shared from the source tree.
target_compile_definitions(tistsl_cli PRIVATE TISTSL_SOURCE_DIR="${TISTSL_ROOT}")

add_executable(tistsl main.cpp)
target_link_libraries(tistsl PRIVATE tistsl_cli)
target_precompile_headers(tistsl REUSE_FROM tistsl_model)
target_compile_options(tistsl PRIVATE -fPIC)  # matches the shared precompiled header
set_target_properties(tistsl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
