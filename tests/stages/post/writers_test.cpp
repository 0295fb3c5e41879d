#include "stages/post/writers.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "stages/io/pfm.h"
#include "stages/io/ply.h"
#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

namespace fs = std::filesystem;

FrameResult result(const std::string& name, std::size_t index) {
  FrameResult r;
  r.frame.name = name;
  r.frame.index = index;
  r.frame.left = cv::Mat(8, 12, CV_8UC3, cv::Scalar(40, 80, 120));
  r.disparity = cv::Mat(8, 12, CV_32FC1, cv::Scalar(2.5f));
  r.confidence = cv::Mat(8, 12, CV_32FC1, cv::Scalar(0.5f));
  r.vis = cv::Mat(8, 24, CV_8UC3, cv::Scalar(0, 0, 255));
  return r;
}

SequenceInfo calibrated() {
  SequenceInfo info;
  StereoGeometry g;
  g.focal_px = 10.0;
  g.baseline = 2.0;
  g.Q = (cv::Mat_<double>(4, 4) << 1, 0, 0, -6, 0, 1, 0, -4, 0, 0, 0, 10, 0, 0, 0.5, 0);
  info.geometry = g;
  return info;
}

std::vector<std::string> files_under(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Writers, NameFilesAfterTheInputFrame) {
  const std::string out = tistsl::testing::scratch_dir("writers");
  std::vector<std::unique_ptr<SinkStage>> sinks;
  sinks.push_back(create_disparity_writer(out, /*png16=*/true));
  sinks.push_back(create_depth_writer(out));
  sinks.push_back(create_confidence_writer(out));
  sinks.push_back(create_vis_writer(out));
  sinks.push_back(create_point_cloud_writer(out));
  FrameResult r = result("left000007", 7);
  r.depth = cv::Mat(8, 12, CV_32FC1, cv::Scalar(8.0f));
  for (auto& s : sinks) {
    EXPECT_EQ(s->concurrency(), Concurrency::kParallel);
    s->begin(calibrated());
    s->consume(r);
    s->finish();
  }
  EXPECT_EQ(files_under(out),
            (std::vector<std::string>{"confidence/left000007.png", "depth/left000007.pfm",
                                      "disparity/left000007.pfm", "disparity/left000007.png",
                                      "pointcloud/left000007.ply", "vis/left000007.png"}));
  EXPECT_EQ(cv::norm(read_pfm(out + "/disparity/left000007.pfm"), r.disparity, cv::NORM_INF), 0);
  EXPECT_EQ(read_pfm(out + "/depth/left000007.pfm").at<float>(3, 3), 8.0f);
  const cv::Mat confidence = cv::imread(out + "/confidence/left000007.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(confidence.type(), CV_16UC1);
  EXPECT_EQ(confidence.at<uint16_t>(0, 0), 32768);  // round(0.5 * 65535)
  EXPECT_EQ(read_ply(out + "/pointcloud/left000007.ply").points.size(), 96u);
}

TEST(Writers, SkipFieldsTheFrameDoesNotCarry) {
  const std::string out = tistsl::testing::scratch_dir("writers");
  FrameResult r = result("a", 0);
  r.confidence = cv::Mat();
  r.vis = cv::Mat();
  for (auto make : {create_depth_writer, create_confidence_writer, create_vis_writer}) {
    auto sink = make(out);
    sink->begin(SequenceInfo{});
    sink->consume(r);
  }
  auto cloud = create_point_cloud_writer(out);
  cloud->begin(SequenceInfo{});  // no geometry: no points
  cloud->consume(r);
  EXPECT_TRUE(files_under(out).empty());
}

TEST(Writers, OutputNameFallsBackToTheIndex) {
  StereoFrame frame;
  frame.index = 12;
  EXPECT_EQ(output_name(frame), "frame_000012");
  frame.name = "img01";
  EXPECT_EQ(output_name(frame), "img01");
}

TEST(VideoWriter, RenamesTheVideoWhenTheRunFinishes) {
  const std::string out = tistsl::testing::scratch_dir("video");
  auto video = create_video_writer(out, 5.0);
  EXPECT_EQ(video->concurrency(), Concurrency::kSerial);
  video->begin(SequenceInfo{});
  for (std::size_t i = 0; i < 3; ++i) video->consume(result("f" + std::to_string(i), i));
  EXPECT_EQ(files_under(out), std::vector<std::string>{"vis/.video.partial.mp4"});
  video->finish();
  EXPECT_EQ(files_under(out), std::vector<std::string>{"vis/video.mp4"});
  cv::VideoCapture capture(out + "/vis/video.mp4");
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_COUNT), 3);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), 24);
}

TEST(VideoWriter, AFailedRunLeavesNoVideo) {
  const std::string out = tistsl::testing::scratch_dir("video");
  {
    auto video = create_video_writer(out);
    video->begin(SequenceInfo{});
    video->consume(result("f0", 0));
    FrameResult wider = result("f1", 1);
    wider.vis = cv::Mat(8, 30, CV_8UC3);
    EXPECT_THROW(video->consume(wider), std::runtime_error);
  }  // destroyed without finish(), as after a failed run
  EXPECT_TRUE(files_under(out).empty());
  EXPECT_THROW(create_video_writer(out, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::stages
