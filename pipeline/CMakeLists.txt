# tistsl_pipeline: oneTBB flow graphs built from stages, the stage registry, plugins.
add_library(tistsl_pipeline
  thread_budget.cpp
  memory_policy.cpp
)
target_include_directories(tistsl_pipeline PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_pipeline PUBLIC tistsl_stages TBB::tbb)
target_precompile_headers(tistsl_pipeline REUSE_FROM tistsl_model)
