#include "stages/training/training_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <set>
#include <stdexcept>

#include "stages/synth/synth_writer.h"
#include "stages/synth/synthetic_video.h"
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

TEST(TrainingData, KeyframeClipsEndAtTheLabelledFrame) {
  const std::string dir = synthetic_directory("training_data_keyframes", 8);
  for (const int t : {1, 2, 4, 5, 6, 7}) {
    ASSERT_TRUE(fs::remove(fs::path(dir) / "disparity" / (synth_frame_name(t) + ".pfm"))) << t;
  }
  Dataset dataset = open_training_data({dir}, "directory");
  ASSERT_EQ(dataset.sequences[0].labelled, (std::vector<std::size_t>{0, 3}));
  const std::vector<KeyframeClip> clips = keyframe_clips(dataset, 4);
  ASSERT_EQ(clips.size(), 2u);
  // Frame 0 has no frame before it: frames 0..3, seen last to first.
  EXPECT_EQ(clips[0].clip.first, 0u);
  EXPECT_TRUE(clips[0].reversed);
  // Frame 3 has three before it: frames 0..3 in time order.
  EXPECT_EQ(clips[1].clip.first, 0u);
  EXPECT_FALSE(clips[1].reversed);
  EXPECT_TRUE(keyframe_clips(dataset, 9).empty());  // the sequence is shorter than the clip
  const TrainingSampler sampler(dataset, 4);
  EXPECT_EQ(sampler.keyframe_clip_count(), 2u);
  AugmentOptions crop;
  crop.crop_height = 32;
  crop.crop_width = 64;
  crop.photometric = false;
  TrainingRng rng(5);
  for (int draw = 0; draw < 6; ++draw) {
    const std::vector<TrainingClip> drawn =
        draw_keyframe_clips(dataset, sampler, rng, BatchShard{0, 1}, crop);
    ASSERT_EQ(drawn.size(), 1u);
    const TrainingClip& clip = drawn[0];
    ASSERT_EQ(clip.valid.size(), 4u);
    // The last frame the network sees is the keyframe, with its ground truth; of the others only
    // frame 0 or 3 (the other keyframe) may be labelled, never frames 1 and 2 (seen 2nd and 3rd).
    EXPECT_GT(cv::countNonZero(clip.valid[3]), 0);
    EXPECT_EQ(cv::countNonZero(clip.valid[1]), 0);
    EXPECT_EQ(cv::countNonZero(clip.valid[2]), 0);
    EXPECT_GT(cv::countNonZero(clip.valid[0]), 0);
    EXPECT_EQ(cv::countNonZero(clip.disparity[1]), 0);
  }
}

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// Data-parallel sharding: two processes drawing halves of a batch of 4 get exactly the samples,
// crops and augmentation of one process drawing all 4, and their generators stay in step.
TEST(TrainingData, ShardsOfABatchAreTheSamplesOfTheWholeBatch) {
  const std::string dir = synthetic_directory("training_data_shards", 6);
  Dataset dataset = open_training_data({dir}, "auto");
  const TrainingSampler sampler(dataset, 3);
  AugmentOptions augment;
  augment.crop_height = 32;
  augment.crop_width = 64;
  TrainingRng whole(5), rank0(5), rank1(5);
  for (int step = 0; step < 2; ++step) {
    const std::vector<TrainingPair> all = draw_pairs(dataset, sampler, whole, 4, augment);
    std::vector<TrainingPair> shards =
        draw_pairs(dataset, sampler, rank0, batch_shard(2, 0), augment);
    for (TrainingPair& pair : draw_pairs(dataset, sampler, rank1, batch_shard(2, 1), augment)) {
      shards.push_back(pair);
    }
    ASSERT_EQ(shards.size(), 4u);
    for (std::size_t j = 0; j < 4; ++j) {
      EXPECT_TRUE(same_image(all[j].left, shards[j].left)) << "step " << step << " sample " << j;
      EXPECT_TRUE(same_image(all[j].right, shards[j].right)) << "step " << step << " sample " << j;
      EXPECT_TRUE(same_image(all[j].disparity, shards[j].disparity)) << "sample " << j;
    }
    EXPECT_FALSE(same_image(all[0].left, all[1].left));  // samples of a batch differ
    const std::vector<TrainingClip> clips = draw_clips(dataset, sampler, whole, 2, augment);
    const std::vector<TrainingClip> second =
        draw_clips(dataset, sampler, rank1, batch_shard(1, 1), augment);
    draw_clips(dataset, sampler, rank0, batch_shard(1, 0), augment);
    ASSERT_EQ(second.size(), 1u);
    for (std::size_t t = 0; t < 3; ++t) {
      EXPECT_TRUE(same_image(clips[1].student_left[t], second[0].student_left[t])) << t;
      EXPECT_TRUE(same_image(clips[1].teacher_right[t], second[0].teacher_right[t])) << t;
    }
    EXPECT_EQ(whole.state(), rank0.state());
    EXPECT_EQ(rank0.state(), rank1.state());
  }
  EXPECT_THROW(batch_shard(2, -1), std::invalid_argument);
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
