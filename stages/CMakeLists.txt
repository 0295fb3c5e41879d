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
  io/image_file.cpp
  # geometry/: depth, calibration, rectification
  geometry/depth.cpp
  geometry/calibration.cpp
  geometry/rectification.cpp
  geometry/vertical_disparity.cpp
  geometry/scared_depth.cpp
  # video/: stereo video directories and frames
  video/image_sequence.cpp
  video/video_sequence.cpp
  video/stack_layout.cpp
  video/folder_pairs.cpp
  video/video_pairs.cpp
  video/stacked_pairs.cpp
  video/ground_truth.cpp
  video/stereo_directory.cpp
  # datasets/: dataset adapters
  datasets/layout.cpp
  datasets/dataset.cpp
  datasets/file_pair_sequence.cpp
  datasets/middlebury.cpp
  datasets/kitti.cpp
  datasets/scene_flow.cpp
  datasets/hamlyn.cpp
  datasets/scared.cpp
  datasets/open_dataset.cpp
  # synth/: synthetic stereo video
  synth/synth_options.cpp
  synth/procedural_noise.cpp
  synth/deforming_surface.cpp
  synth/camera_path.cpp
  synth/tissue_texture.cpp
  synth/instruments.cpp
  synth/smoke.cpp
  synth/sensor_model.cpp
  synth/synth_domain.cpp
  synth/synthetic_video.cpp
  synth/synth_writer.cpp
  # eval/: metrics and statistics
  eval/disparity_metrics.cpp
  eval/confidence_metrics.cpp
  eval/dynamic_stereo_metrics.cpp
  eval/depth_metrics.cpp
  eval/sequence_evaluator.cpp
  eval/significance.cpp
  eval/comparison.cpp
  eval/pictures.cpp
  eval/sequence_pictures.cpp
  eval/results_text.cpp
  eval/report.cpp
  eval/eval_inputs.cpp
  eval/folder_evaluation.cpp
  # matchers/, post/: the LibTorch-free stages (SGBM, ST-CFM, depth, pictures, writers)
  matchers/sgbm_matcher.cpp
  matchers/st_cfm.cpp
  post/post_stages.cpp
  post/writers.cpp
  # training/: sampling, augmentation, schedule, log, configuration (LibTorch-free)
  training/training_rng.cpp
  training/augmentation.cpp
  training/training_data.cpp
  training/one_cycle.cpp
  training/training_log.cpp
  training/train_config.cpp
  training/train_fields.cpp
)
target_include_directories(tistsl_data PUBLIC ${TISTSL_ROOT})
target_link_libraries(tistsl_data PUBLIC ${OpenCV_LIBS} PRIVATE nlohmann_json::nlohmann_json)
# eval/significance.cpp: Boost.Math's header-only distributions (students_t, normal).
find_package(Boost REQUIRED)
target_link_libraries(tistsl_data PRIVATE Boost::headers)

add_library(tistsl_stages
  network/image_tensor.cpp
  network/network_loading.cpp
  network/precision.cpp
  network/op_profiler.cpp
  matchers/network_matcher.cpp
  # training/: the trainer, its losses, checkpoints and the run loop
  training/training_losses.cpp
  training/teacher_crop.cpp
  training/trainer.cpp
  training/checkpoint.cpp
  training/train_run.cpp
  training/data_parallel.cpp
)
target_include_directories(tistsl_stages PUBLIC ${TISTSL_ROOT})
# training/data_parallel.cpp: c10d's Gloo process group (headers guarded by USE_C10D_GLOO, the
# code in libtorch_cpu, linked explicitly). A CUDA LibTorch with NCCL: -DTISTSL_NCCL=ON.
option(TISTSL_NCCL "data-parallel training on cuda through c10d's NCCL backend" OFF)
set_property(SOURCE training/data_parallel.cpp APPEND PROPERTY COMPILE_DEFINITIONS USE_C10D_GLOO
  $<$<BOOL:${TISTSL_NCCL}>:USE_C10D_NCCL>)
find_library(TISTSL_TORCH_CPU_LIBRARY torch_cpu HINTS ${TORCH_INSTALL_PREFIX}/lib REQUIRED)
target_link_libraries(tistsl_stages PRIVATE ${TISTSL_TORCH_CPU_LIBRARY})
target_link_libraries(tistsl_stages PUBLIC tistsl_model tistsl_data ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
target_precompile_headers(tistsl_stages REUSE_FROM tistsl_model)
