#include "stages/training/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/weights.h"
#include "stages/network/network_loading.h"
#include "stages/training/training_rng.h"
#include "tests/stages/training/training_fixtures.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;
using testing::tiny_batch;
using testing::tiny_options;
using testing::tiny_student;

// Every tensor a run's future depends on: both models and the AdamW moments, in a fixed order.
std::vector<torch::Tensor> everything(Trainer& trainer) {
  std::vector<torch::Tensor> all;
  for (const auto& [key, t] : model::named_state(*trainer.student())) all.push_back(t);
  for (const auto& [key, t] : model::named_state(*trainer.teacher())) all.push_back(t);
  for (const auto& p : trainer.student()->parameters()) {
    const auto& state = trainer.optimizer().state();
    const auto it = state.find(c10::guts::to_string(p.unsafeGetTensorImpl()));
    if (it == state.end()) continue;
    const auto& adam = static_cast<const torch::optim::AdamWParamState&>(*it->second);
    all.push_back(adam.exp_avg());
    all.push_back(adam.exp_avg_sq());
  }
  return all;
}

void expect_identical(Trainer& a, Trainer& b) {
  const auto x = everything(a);
  const auto y = everything(b);
  ASSERT_EQ(x.size(), y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    ASSERT_TRUE(torch::equal(x[i], y[i])) << "tensor " << i << " differs";
  }
}

TEST(Checkpoint, ResumeContinuesBitIdentically) {
  const std::string path = tistsl::testing::scratch_dir("checkpoint_resume") + "/ck.safetensors";
  const TrainerOptions options = tiny_options(TrainingStage::kV2V);
  std::vector<TrainingBatch> batches;
  for (uint64_t i = 0; i < 2; ++i) batches.push_back(tiny_batch(100 + i));

  Trainer straight(options, tiny_student(1));
  for (const TrainingBatch& batch : batches) straight.step(batch);

  Trainer first_half(options, tiny_student(1));
  first_half.step(batches[0]);
  TrainingRng rng(3);
  rng.uniform(0, 1);
  save_checkpoint(path, first_half, {"{\"identity\": 1}", rng.state()});

  Trainer resumed(options, tiny_student(99));  // other initial weights: all must come from the file
  const LoadedCheckpoint checkpoint = read_checkpoint(path);
  EXPECT_EQ(checkpoint.step, 1);
  EXPECT_EQ(checkpoint.stage, "v2v");
  EXPECT_EQ(checkpoint.info.identity, "{\"identity\": 1}");
  EXPECT_EQ(checkpoint.info.rng_state, rng.state());
  restore_checkpoint(checkpoint, resumed);
  EXPECT_EQ(resumed.step_count(), 1);
  expect_identical(resumed, first_half);
  resumed.step(batches[1]);
  expect_identical(resumed, straight);
}

TEST(Checkpoint, AFailedSaveLeavesThePreviousFileWhole) {
  const std::string dir = tistsl::testing::scratch_dir("checkpoint_atomic");
  const std::string path = dir + "/ck.safetensors";
  Trainer trainer(tiny_options(TrainingStage::kPretrain), tiny_student(2, false));
  save_checkpoint(path, trainer, {"{}", "state"});
  const auto size = fs::file_size(path);
  // Block the temporary file the next save writes, so it fails before renaming.
  fs::create_directory(path + ".tmp-" + std::to_string(::getpid()));
  trainer.step(tiny_batch(3));
  EXPECT_THROW(save_checkpoint(path, trainer, {"{}", "state"}), std::runtime_error);
  EXPECT_EQ(fs::file_size(path), size);
  EXPECT_EQ(read_checkpoint(path).step, 0);
  fs::remove(path + ".tmp-" + std::to_string(::getpid()));
  save_checkpoint(path, trainer, {"{}", "state"});
  EXPECT_EQ(read_checkpoint(path).step, 1);
  for (const auto& entry : fs::directory_iterator(dir)) {  // no temporary file left behind
    EXPECT_EQ(entry.path().filename(), "ck.safetensors");
  }
}

TEST(Checkpoint, RefusesOtherFilesAndOtherStages) {
  const std::string dir = tistsl::testing::scratch_dir("checkpoint_refuse");
  Trainer pretrain(tiny_options(TrainingStage::kPretrain), tiny_student(2, false));
  export_weights(dir + "/weights.safetensors", pretrain.student());
  try {
    read_checkpoint(dir + "/weights.safetensors");
    FAIL() << "exported weights were taken for a checkpoint";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("checkpoint '" + dir + "/weights.safetensors'"),
              std::string::npos)
        << error.what();
  }
  save_checkpoint(dir + "/ck.safetensors", pretrain, {"{}", "state"});
  Trainer i2v(tiny_options(TrainingStage::kI2V), tiny_student(2, false));
  EXPECT_THROW(restore_checkpoint(read_checkpoint(dir + "/ck.safetensors"), i2v),
               std::runtime_error);
}

TEST(Checkpoint, ExportedWeightsLoadForInference) {
  const std::string path = tistsl::testing::scratch_dir("checkpoint_export") + "/w.safetensors";
  Trainer trainer(tiny_options(TrainingStage::kI2V), tiny_student(4));
  export_weights(path, trainer.teacher(), {{"stage", "i2v"}});
  EXPECT_EQ(options_from_weights(path).hidden_dims, model::TisOptions::small().hidden_dims);
  model::TisStereo loaded(model::TisOptions::small());
  model::load_weights(*loaded, path);
  const auto a = model::named_state(*loaded);
  const auto b = model::named_state(*trainer.teacher());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i].second, b[i].second));
  const LoadedNetwork network = load_network(path, "", torch::kCPU);
  EXPECT_NE(network.summary.find(path), std::string::npos) << network.summary;
}

TEST(Checkpoint, ExportedWeightsKeepTheWarmStart) {
  const std::string dir = tistsl::testing::scratch_dir("checkpoint_warm_start");
  model::TisOptions options = model::TisOptions::small();
  options.warm_start = 0.3;
  model::TisStereo network(options);
  export_weights(dir + "/w.safetensors", network);
  EXPECT_DOUBLE_EQ(options_from_weights(dir + "/w.safetensors").warm_start, 0.3);
  EXPECT_DOUBLE_EQ(
      load_network(dir + "/w.safetensors", "", torch::kCPU).network->options().warm_start, 0.3);
  // Files written before the option, and a value out of range, named with the file.
  model::SafetensorsFile file = model::read_safetensors(dir + "/w.safetensors");
  file.metadata.erase("warm_start");
  EXPECT_DOUBLE_EQ(options_from_weights(file, "old.safetensors").warm_start, 0.0);
  file.metadata["warm_start"] = "2";
  try {
    options_from_weights(file, "bad.safetensors");
    FAIL() << "accepted warm_start 2";
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(std::string(error.what()),
              "weights 'bad.safetensors': warm_start must be in [0, 1], got 2.000000");
  }
  file.metadata["warm_start"] = "half";
  EXPECT_THROW(options_from_weights(file, "bad.safetensors"), std::runtime_error);
}

TEST(Checkpoint, ExportedWeightsKeepTheTemporalFilter) {
  const std::string dir = tistsl::testing::scratch_dir("checkpoint_temporal_filter");
  model::TisOptions options = model::TisOptions::small();
  options.temporal_filter = 0.4;
  options.temporal_filter_px = 1.7;
  model::TisStereo network(options);
  export_weights(dir + "/w.safetensors", network);
  const model::TisOptions loaded =
      load_network(dir + "/w.safetensors", "", torch::kCPU).network->options();
  EXPECT_DOUBLE_EQ(loaded.temporal_filter, 0.4);
  EXPECT_DOUBLE_EQ(loaded.temporal_filter_px, 1.7);
  // Files written before the option load as the paper's model; bad values name the file.
  model::SafetensorsFile file = model::read_safetensors(dir + "/w.safetensors");
  EXPECT_EQ(file.metadata.at("temporal_filter"), "0.4");  // readable, and exact
  EXPECT_EQ(file.metadata.at("temporal_filter_px"), "1.7");
  file.metadata.erase("temporal_filter");
  file.metadata.erase("temporal_filter_px");
  EXPECT_DOUBLE_EQ(options_from_weights(file, "old.safetensors").temporal_filter, 0.0);
  EXPECT_DOUBLE_EQ(options_from_weights(file, "old.safetensors").temporal_filter_px, 1.0);
  file.metadata["temporal_filter_px"] = "0";
  try {
    options_from_weights(file, "bad.safetensors");
    FAIL() << "accepted temporal_filter_px 0";
  } catch (const std::runtime_error& error) {
    EXPECT_EQ(std::string(error.what()),
              "weights 'bad.safetensors': temporal_filter_px must be a positive number of "
              "pixels, got 0.000000");
  }
}

}  // namespace
}  // namespace tistsl::stages
