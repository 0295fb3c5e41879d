// The target-domain options of the synthetic video: photometric effects keep the ground truth
// bit for bit, instruments occlude with their own exact disparity in both views, presets differ.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/synth/sensor_model.h"
#include "stages/synth/synth_domain.h"
#include "stages/synth/synthetic_video.h"
#include "tests/stages/synth/image_warp.h"

namespace tistsl::stages {
namespace {

using testing::mean_abs_difference;
using testing::sample_shifted;

SynthOptions small_options() {
  SynthOptions options;
  options.width = 160;
  options.height = 128;
  options.frames = 3;
  options.seed = 11;
  return options;
}

double max_difference(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

// Every photometric option at a strong setting: the geometry must not notice.
SynthOptions photometric(SynthOptions options) {
  options.palette = "pale";
  options.lighting = "cool";
  options.vignetting = 0.5;
  options.noise_sigma = 4.0;
  options.shot_noise = 0.5;
  options.exposure = 1.6;
  options.exposure_flicker = 0.1;
  options.white_balance_flicker = 0.05;
  options.smoke_density = 0.8;
  options.motion_blur = 0.5;
  options.blur_samples = 3;
  return options;
}

TEST(SynthRealism, GroundTruthIsUnchangedByNoiseFlickerSmokeAndBlur) {
  const SyntheticVideo clean(small_options());
  const SyntheticVideo shot(photometric(small_options()));
  for (int t = 0; t < 2; ++t) {
    const SynthFrame a = clean.render(t), b = shot.render(t);
    EXPECT_EQ(max_difference(a.disparity, b.disparity), 0.0) << "frame " << t;
    EXPECT_EQ(max_difference(a.flow, b.flow), 0.0) << "frame " << t;
    EXPECT_GT(mean_abs_difference(a.left, b.left, cv::Mat()), 3.0) << "the options change pixels";
  }
}

// Noise and flicker change pixel values only: the left view still matches the right one
// warped by the disparity, to within the noise.
TEST(SynthRealism, RightWarpedByDisparityStillMatchesUnderNoiseAndFlicker) {
  SynthOptions options = small_options();
  options.noise_sigma = 2.0;
  options.exposure_flicker = 0.1;
  const SynthFrame frame = SyntheticVideo(options).render(1);
  const cv::Mat mask = (frame.disparity > 0) & (frame.highlight == 0);
  const cv::Mat warped = sample_shifted(frame.right, -frame.disparity, cv::Mat());
  const double error = mean_abs_difference(frame.left, warped, mask);
  const double unwarped = mean_abs_difference(frame.left, frame.right, mask);
  std::cout << "noisy warp error " << error << " grey levels, unwarped " << unwarped << "\n";
  // Bilinear sampling averages the right view's noise: expect about sqrt(1 + 1/2) * 0.8 sigma.
  EXPECT_LT(error, 3.0);
  EXPECT_GT(unwarped, 4.0 * error);
}

TEST(SynthRealism, NoiseHasTheRequestedSpreadAndDiffersPerViewAndFrame) {
  SynthOptions options = small_options();
  const SyntheticVideo clean(options);
  options.noise_sigma = 5.0;
  const SyntheticVideo noisy(options);
  const SynthFrame a = clean.render(0), b = noisy.render(0), c = noisy.render(1);
  cv::Mat residual;
  cv::Mat(b.left).convertTo(residual, CV_64F);
  cv::Mat reference;
  cv::Mat(a.left).convertTo(reference, CV_64F);
  residual -= reference;
  cv::Scalar mean, spread;
  cv::meanStdDev(residual.reshape(1), mean, spread);
  EXPECT_NEAR(mean[0], 0.0, 0.2);
  EXPECT_NEAR(spread[0], 5.0, 0.4) << "clipping at 0/255 only trims a little";
  cv::Mat left_noise = b.left - a.left, right_noise = b.right - a.right;
  EXPECT_GT(cv::norm(left_noise, right_noise, cv::NORM_L1), 0.0) << "views share their noise";
  const SynthFrame a1 = clean.render(1);
  EXPECT_GT(cv::norm(cv::Mat(b.left - a.left), cv::Mat(c.left - a1.left), cv::NORM_L1), 0.0);
  EXPECT_EQ(max_difference(noisy.render(0).left, b.left), 0.0) << "same seed, same noise";
}

TEST(SynthRealism, ExposureFlickersPerFrameAndWhiteBalancePerView) {
  SynthOptions options = small_options();
  options.frames = 12;
  options.exposure_flicker = 0.1;
  const SensorModel exposure_only(options, 5);
  std::vector<double> gains;
  for (int t = 0; t < 12; ++t) {
    const cv::Vec3d left = exposure_only.gain(t, 0), right = exposure_only.gain(t, 1);
    EXPECT_EQ(left, right) << "exposure is shared by both views";
    EXPECT_DOUBLE_EQ(left[0], left[2]);
    gains.push_back(std::log(left[0]));
  }
  cv::Scalar mean, spread;
  cv::meanStdDev(gains, mean, spread);
  EXPECT_GT(spread[0], 0.03);
  EXPECT_LT(spread[0], 0.25);
  options.exposure_flicker = 0.0;
  options.white_balance_flicker = 0.05;
  const SensorModel balance_only(options, 5);
  EXPECT_NE(balance_only.gain(3, 0), balance_only.gain(3, 1));
  EXPECT_NE(balance_only.gain(3, 0)[0], balance_only.gain(3, 0)[1]);
}

TEST(SynthRealism, ExposureScalesTheGainOfEveryFrameAndView) {
  SynthOptions options = small_options();
  options.exposure_flicker = 0.1;
  options.white_balance_flicker = 0.05;
  const SensorModel as_lit(options, 5);
  options.exposure = 2.0;
  const SensorModel brighter(options, 5);
  for (int t = 0; t < 3; ++t) {
    for (int view = 0; view < 2; ++view) {
      const cv::Vec3d a = as_lit.gain(t, view), b = brighter.gain(t, view);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[c], 2.0 * a[c], 1e-12) << t << " " << view;
    }
  }
}

SynthOptions with_instruments() {
  SynthOptions options = small_options();
  options.instruments = 2;
  options.highlight_strength = 0.0;  // matte, so that warps compare colours exactly
  return options;
}

TEST(SynthRealism, InstrumentsAreInFrontWithTheirOwnDisparityInBothViews) {
  const SynthFrame clean = SyntheticVideo(small_options()).render(1);
  const SynthFrame frame = SyntheticVideo(with_instruments()).render(1);
  const cv::Mat tool = frame.instrument != 0;
  const int tool_pixels = cv::countNonZero(tool);
  std::cout << "instrument pixels " << tool_pixels << " of " << tool.total() << "\n";
  ASSERT_GT(tool_pixels, static_cast<int>(tool.total() / 50));
  ASSERT_LT(tool_pixels, static_cast<int>(tool.total() / 2));
  // In front of the tissue: larger disparity than the tissue at the same pixel.
  int in_front = 0, known = 0;
  for (int y = 0; y < tool.rows; ++y) {
    for (int x = 0; x < tool.cols; ++x) {
      if (!tool.at<uchar>(y, x) || frame.disparity.at<float>(y, x) <= 0.0f) continue;
      ++known;
      in_front += frame.disparity.at<float>(y, x) > clean.disparity.at<float>(y, x) + 1.0f;
    }
  }
  ASSERT_GT(known, tool_pixels / 3);
  EXPECT_EQ(in_front, known);
  // Elsewhere the tissue is untouched.
  EXPECT_EQ(cv::norm(frame.disparity, clean.disparity, cv::NORM_INF, frame.instrument == 0), 0.0);
  // The match of every instrument pixel, x - d in the right view, is on the instrument there.
  const cv::Mat right_tool = sample_shifted(frame.right_instrument, -frame.disparity, cv::Mat());
  const cv::Mat inside = tool & (frame.disparity > 0);
  const cv::Mat matched = inside & (right_tool > 250);
  EXPECT_GT(cv::countNonZero(matched), 0.95 * cv::countNonZero(inside));
  // And the colours agree there: the instrument's disparity is the one that matches.
  const cv::Mat warped = sample_shifted(frame.right, -frame.disparity, cv::Mat());
  const double error = mean_abs_difference(frame.left, warped, matched);
  const double tissue_disparity_error = mean_abs_difference(
      frame.left, sample_shifted(frame.right, -clean.disparity, cv::Mat()), matched);
  std::cout << "instrument warp error " << error << ", with the tissue's disparity "
            << tissue_disparity_error << "\n";
  // What remains is bilinear sampling across the shaft's silhouette and its markings.
  EXPECT_LT(error, 3.0);
  EXPECT_GT(tissue_disparity_error, 20.0 * error);
}

// A darker instrument changes the instrument's pixels only, in proportion (matte: no highlights).
TEST(SynthRealism, InstrumentReflectanceScalesTheInstrumentsOnly) {
  SynthOptions options = with_instruments();
  const SynthFrame as_made = SyntheticVideo(options).render(1);
  options.instrument_reflectance = 0.5;
  const SynthFrame darker = SyntheticVideo(options).render(1);
  EXPECT_EQ(max_difference(as_made.disparity, darker.disparity), 0.0);
  EXPECT_EQ(max_difference(as_made.instrument, darker.instrument), 0.0);
  const cv::Mat tissue = as_made.instrument == 0;
  EXPECT_EQ(cv::norm(as_made.left, darker.left, cv::NORM_INF, tissue), 0.0);
  const cv::Mat tool = as_made.instrument != 0;
  const double ratio = cv::mean(darker.left, tool)[1] / cv::mean(as_made.left, tool)[1];
  std::cout << "instrument grey ratio at reflectance 0.5: " << ratio << "\n";
  EXPECT_NEAR(ratio, 0.5, 0.05);
}

TEST(SynthRealism, InstrumentFlowFollowsTheirRigidMotion) {
  const SyntheticVideo video(with_instruments());
  const SynthFrame now = video.render(1), next = video.render(2);
  std::vector<cv::Mat> flow(2);
  cv::split(now.flow, flow);
  const cv::Mat later_tool = sample_shifted(next.instrument, flow[0], flow[1]);
  const cv::Mat mask = (now.instrument != 0) & (later_tool > 250);
  ASSERT_GT(cv::countNonZero(mask), 100);
  const cv::Mat warped = sample_shifted(next.left, flow[0], flow[1]);
  const double error = mean_abs_difference(now.left, warped, mask);
  const double unwarped = mean_abs_difference(now.left, next.left, mask);
  std::cout << "instrument flow warp error " << error << ", unwarped " << unwarped << "\n";
  EXPECT_LT(error, 3.0);
  EXPECT_GT(unwarped, 2.0 * error);
}

TEST(SynthRealism, SmokeDriftsAndLightMotionMovesTheHighlights) {
  SynthOptions options = small_options();
  options.smoke_density = 0.8;
  const SyntheticVideo smoky(options);
  const SynthFrame clean = SyntheticVideo(small_options()).render(0);
  const SynthFrame a = smoky.render(0);
  EXPECT_GT(mean_abs_difference(a.left, clean.left, cv::Mat()), 2.0);
  options.smoke_density = 0.0;
  options.light_motion_mm = 5.0;
  const SynthFrame lit = SyntheticVideo(options).render(2);
  const SynthFrame still = SyntheticVideo(small_options()).render(2);
  EXPECT_GT(cv::norm(lit.highlight, still.highlight, cv::NORM_L1), 0.0);
  EXPECT_EQ(max_difference(lit.disparity, still.disparity), 0.0);
}

TEST(SynthRealism, EveryOptionOnStillGivesTheSameBytesForTheSameSeed) {
  SynthOptions options = photometric(small_options());
  options.instruments = 3;
  options.light_motion_mm = 2.0;
  const SynthFrame a = SyntheticVideo(options).render(1), b = SyntheticVideo(options).render(1);
  EXPECT_EQ(max_difference(a.left, b.left), 0.0);
  EXPECT_EQ(max_difference(a.right, b.right), 0.0);
  EXPECT_EQ(max_difference(a.disparity, b.disparity), 0.0);
  options.seed += 1;
  EXPECT_GT(max_difference(SyntheticVideo(options).render(1).left, a.left), 0.0);
}

TEST(SynthDomain, SourceIsTheCleanVideoAndTargetDiffers) {
  const SynthOptions source = apply_synth_domain("source", small_options());
  const SynthOptions target = apply_synth_domain("target", small_options());
  const SynthFrame s = SyntheticVideo(source).render(0);
  EXPECT_EQ(max_difference(s.left, SyntheticVideo(small_options()).render(0).left), 0.0);
  EXPECT_NE(target.palette, source.palette);
  EXPECT_NE(target.lighting, source.lighting);
  EXPECT_GT(target.noise_sigma, 0.0);
  EXPECT_GT(target.exposure_flicker, 0.0);
  EXPECT_GT(target.instruments, 0);
  EXPECT_GT(target.smoke_density, 0.0);
  EXPECT_EQ(target.width, source.width) << "presets leave the size alone";
  const SynthFrame t = SyntheticVideo(target).render(0);
  const cv::Scalar source_mean = cv::mean(s.left), target_mean = cv::mean(t.left);
  std::cout << "mean BGR source " << source_mean << ", target " << target_mean << "\n";
  EXPECT_GT(cv::norm(source_mean - target_mean), 15.0) << "the domains look alike";
  EXPECT_THROW(apply_synth_domain("mars"), std::invalid_argument);
}

TEST(SynthOptions, RealismOptionsAreValidatedWithOneLineNamingTheOption) {
  auto message = [](auto change) {
    SynthOptions options = small_options();
    change(options);
    try {
      validate_synth_options(options);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([](SynthOptions& o) { o.palette = "green"; }),
            "synth option palette must be pink, liver or pale, got green");
  EXPECT_EQ(message([](SynthOptions& o) { o.instruments = 5; }),
            "synth option instruments must be in [0, 4], got 5");
  EXPECT_EQ(message([](SynthOptions& o) { o.noise_sigma = -1; }),
            "synth option noise_sigma must be in [0, 64] grey levels, got -1");
  EXPECT_EQ(message([](SynthOptions& o) { o.label_every = 0; }),
            "synth option label_every must be >= 1, got 0");
  EXPECT_EQ(message([](SynthOptions& o) { o.exposure = 0; }),
            "synth option exposure must be in [0.05, 8], got 0");
  EXPECT_EQ(message([](SynthOptions& o) { o.instrument_reflectance = 5; }),
            "synth option instrument_reflectance must be in [0.05, 4], got 5");
  EXPECT_EQ(message([](SynthOptions& o) { o.smoke_density = 1.5; }),
            "synth option smoke_density must be in [0, 1], got 1.5");
}

TEST(SynthOptions, LabelledFramesFollowLabelEveryAndLabelFirst) {
  SynthOptions options = small_options();
  options.label_every = 3;
  EXPECT_TRUE(synth_frame_labelled(options, 0));
  EXPECT_FALSE(synth_frame_labelled(options, 1));
  EXPECT_TRUE(synth_frame_labelled(options, 6));
  options.label_first = true;
  EXPECT_TRUE(synth_frame_labelled(options, 0));
  EXPECT_FALSE(synth_frame_labelled(options, 3));
}

}  // namespace
}  // namespace tistsl::stages
