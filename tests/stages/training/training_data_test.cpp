#include "stages/training/training_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <stdexcept>

#include "stages/synth/synth_writer.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

std::string synthetic_directory(const std::string& name, int frames) {
  const std::string dir = tistsl::testing::scratch_dir(name) + "/video";
  SynthOptions options;
  options.width = 96;
  options.height = 64;
  options.frames = frames;
  write_synthetic_video(dir, options, false);
  return dir;
}

TEST(TrainingData, StereoDirectoryFramesWithDisparityAreLabelled) {
  const std::string dir = synthetic_directory("training_data_labels", 5);
  Dataset dataset = open_training_data({dir}, "auto");
  EXPECT_EQ(dataset.kind, "directory");
  ASSERT_EQ(dataset.sequences.size(), 1u);
  EXPECT_EQ(frame_count(dataset), 5u);
  EXPECT_EQ(dataset.sequences[0].labelled, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  // Without its ground-truth file a frame is no longer labelled.
  const StereoFrame third = read_frame(dataset, {0, 2});
  ASSERT_FALSE(third.disparity.empty());
  fs::remove(fs::path(dir) / "disparity" / (third.name + ".pfm"));
  Dataset reopened = open_training_data({dir}, "directory");
  EXPECT_EQ(reopened.sequences[0].labelled, (std::vector<std::size_t>{0, 1, 3, 4}));
}

TEST(TrainingData, MergesRootsAndSamplesReproducibly) {
  const std::string a = synthetic_directory("training_data_a", 4);
  const std::string b = synthetic_directory("training_data_b", 6);
  Dataset dataset = open_training_data({a, b}, "auto");
  EXPECT_EQ(dataset.kind, "directory+directory");
  EXPECT_EQ(dataset.sequences.size(), 2u);
  const TrainingSampler sampler(dataset, 4);
  EXPECT_EQ(sampler.labelled_count(), 10u);
  EXPECT_EQ(sampler.clip_count(), 1u + 3u);
  TrainingRng rng(1), same(1);
  std::set<std::size_t> sequences;
  for (int i = 0; i < 30; ++i) {
    const FrameRef f = sampler.labelled(rng);
    const FrameRef g = sampler.labelled(same);
    EXPECT_EQ(f.sequence, g.sequence);
    EXPECT_EQ(f.index, g.index);
    sequences.insert(f.sequence);
    const ClipRef c = sampler.clip(rng);
    sampler.clip(same);
    EXPECT_EQ(c.length, 4u);
  }
  EXPECT_EQ(sequences.size(), 2u);
  AugmentOptions crop;
  crop.crop_height = 32;
  crop.crop_width = 64;
  const std::vector<TrainingClip> clips = draw_clips(dataset, sampler, rng, 2, crop);
  ASSERT_EQ(clips.size(), 2u);
  EXPECT_EQ(clips[1].student_right.size(), 4u);
  EXPECT_EQ(draw_pairs(dataset, sampler, rng, 3, crop).size(), 3u);
}

TEST(TrainingData, ErrorsNameTheRootAndTheRule) {
  const std::string empty = tistsl::testing::scratch_dir("training_data_empty");
  try {
    open_training_data({empty}, "auto");
    FAIL() << "an empty folder opened";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("training data '" + empty + "'"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(open_training_data({empty}, "flickr"), std::invalid_argument);
  EXPECT_THROW(open_training_data({}, "auto"), std::invalid_argument);
  Dataset none;
  const TrainingSampler sampler(none, 4);
  TrainingRng rng;
  EXPECT_THROW(sampler.labelled(rng), std::logic_error);
  EXPECT_THROW(sampler.clip(rng), std::logic_error);
}

}  // namespace
}  // namespace tistsl::stages
