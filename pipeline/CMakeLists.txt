# tistsl_pipeline: oneTBB flow graphs built from stages, the stage registry, plugins.
add_library(tistsl_pipeline
  thread_budget.cpp
  memory_policy.cpp
  stage_registry.cpp
  builtin_stages.cpp
  plugins.cpp
  graph_runner.cpp
  run_report.cpp
  inference_graph.cpp
  progress.cpp
  inference_plan.cpp
  report_json.cpp
  v2v_training_graph.cpp
)
target_include_directories(tistsl_pipeline PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_pipeline PUBLIC tistsl_stages TBB::tbb nlohmann_json::nlohmann_json
  ${CMAKE_DL_LIBS})
target_precompile_headers(tistsl_pipeline REUSE_FROM tistsl_model)

# The example stage plugin (plugins/temporal_median/), built with the pipeline it plugs into.
add_subdirectory(${TISTSL_ROOT}/plugins/temporal_median
                 ${CMAKE_BINARY_DIR}/plugins/temporal_median)
