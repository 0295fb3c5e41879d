#include "stages/synth/deforming_surface.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stages/synth/camera_path.h"
#include "stages/synth/procedural_noise.h"

namespace tistsl::stages {
namespace {

constexpr double kTangent = 0.8;  // the widest ray the tests cast

DeformingSurface make_surface(const SynthOptions& options) {
  SeededRandom random(options.seed);
  return DeformingSurface(options, kTangent, random);
}

TEST(DeformingSurface, MaterialAtInvertsTheSliding) {
  SynthOptions options;
  options.deformation_mm = 3.0;
  const DeformingSurface surface = make_surface(options);
  SeededRandom random(1);
  for (int i = 0; i < 200; ++i) {
    const cv::Vec2d material(random.uniform(-40, 40), random.uniform(-40, 40));
    const double t = random.uniform(0, 50);
    const cv::Vec3d point = surface.position(material, t);
    const cv::Vec2d back = surface.material_at(cv::Vec2d(point[0], point[1]), t);
    ASSERT_LT(cv::norm(back - material), 1e-9) << "at t " << t;
  }
  // The sliding is real: material points move sideways over time.
  EXPECT_GT(cv::norm(surface.position({0, 0}, 10) - surface.position({0, 0}, 0)), 0.1);
}

TEST(DeformingSurface, StaysWithinTheDepthRange) {
  SynthOptions options;
  options.min_depth_mm = 30;
  options.max_depth_mm = 50;
  const DeformingSurface surface = make_surface(options);
  SeededRandom random(2);
  for (int i = 0; i < 2000; ++i) {
    const double z =
        surface.height({random.uniform(-200, 200), random.uniform(-200, 200)}, i * 0.37);
    ASSERT_GT(z, 30.0);
    ASSERT_LT(z, 50.0);
  }
}

TEST(DeformingSurface, RaysHitTheSurfaceOnTheRay) {
  const DeformingSurface surface = make_surface(SynthOptions{});
  SeededRandom random(3);
  int most_steps = 0;
  for (int i = 0; i < 500; ++i) {
    const cv::Vec3d origin(random.uniform(-5, 5), random.uniform(-5, 5), random.uniform(-3, 3));
    const cv::Vec3d direction(random.uniform(-0.55, 0.55), random.uniform(-0.55, 0.55), 1.0);
    const double t = random.uniform(0, 20);
    const SurfaceShape::Hit hit = surface.at(t).intersect(origin, direction);
    const cv::Vec3d on_ray = origin + hit.ray_parameter * direction;
    ASSERT_LT(cv::norm(surface.position(hit.material, t) - on_ray), 1e-7);
    most_steps = std::max(most_steps, hit.iterations);
  }
  EXPECT_LE(most_steps, 20);
}

// Central differences of the height along the world plane never exceed the promised bound.
TEST(DeformingSurface, SlopeStaysBelowItsBound) {
  SynthOptions options;
  options.deformation_mm = 2.0;
  const DeformingSurface surface = make_surface(options);
  EXPECT_LE(surface.slope_bound() * kTangent, 0.9 + 1e-12);
  SeededRandom random(4);
  double steepest = 0.0;
  for (int i = 0; i < 4000; ++i) {
    const cv::Vec2d xy(random.uniform(-60, 60), random.uniform(-60, 60));
    const double t = random.uniform(0, 40);
    constexpr double h = 1e-4;
    const auto z = [&](const cv::Vec2d& p) { return surface.height(surface.material_at(p, t), t); };
    const double gx = (z(xy + cv::Vec2d(h, 0)) - z(xy - cv::Vec2d(h, 0))) / (2 * h);
    const double gy = (z(xy + cv::Vec2d(0, h)) - z(xy - cv::Vec2d(0, h))) / (2 * h);
    steepest = std::max(steepest, std::hypot(gx, gy));
  }
  std::cout << "steepest slope found " << steepest << ", bound " << surface.slope_bound()
            << ", relief scale " << surface.relief_scale() << "\n";
  EXPECT_LE(steepest, surface.slope_bound());
  EXPECT_GT(steepest, 0.2 * surface.slope_bound()) << "the bound is needlessly loose";
}

TEST(DeformingSurface, NormalMatchesFiniteDifferencesAndFacesTheCamera) {
  SynthOptions options;
  options.deformation_mm = 3.0;
  const SurfaceShape shape = make_surface(options).at(3.0);
  SeededRandom random(6);
  for (int i = 0; i < 100; ++i) {
    const cv::Vec2d m(random.uniform(-40, 40), random.uniform(-40, 40));
    constexpr double h = 1e-5;
    const cv::Vec3d along_u =
        shape.position(m + cv::Vec2d(h, 0)) - shape.position(m - cv::Vec2d(h, 0));
    const cv::Vec3d along_v =
        shape.position(m + cv::Vec2d(0, h)) - shape.position(m - cv::Vec2d(0, h));
    cv::Vec3d expected = cv::normalize(along_u.cross(along_v));
    if (expected[2] > 0) expected = -expected;
    const SurfaceShape::Point point = shape.point(m);
    ASSERT_LT(cv::norm(point.normal - expected), 1e-6);
    ASSERT_LT(cv::norm(point.position - shape.position(m)), 1e-12);
    ASSERT_LT(point.normal[2], -0.3);
  }
}

TEST(DeformingSurface, WarmStartFindsTheSamePoint) {
  const SurfaceShape shape = make_surface(SynthOptions{}).at(2.0);
  const cv::Vec3d origin(1.0, -2.0, 0.5), direction(0.3, -0.2, 1.0);
  const SurfaceShape::Hit cold = shape.intersect(origin, direction);
  const SurfaceShape::Hit warm = shape.intersect(origin, direction, cold.ray_parameter + 3.0);
  EXPECT_NEAR(warm.ray_parameter, cold.ray_parameter, 1e-9);
  const SurfaceShape::Hit close = shape.intersect(origin, direction, cold.ray_parameter + 1e-7);
  EXPECT_LE(close.iterations, 2);
  EXPECT_NEAR(close.ray_parameter, cold.ray_parameter, 1e-9);
}

TEST(CameraPath, MovesSmoothlyAtTheRequestedSpeed) {
  SynthOptions options;
  options.camera_speed_mm = 0.5;
  SeededRandom random(5);
  const CameraPath path(options, random);
  double fastest = 0.0;
  for (int t = 0; t < 200; ++t) {
    const double step = cv::norm(path.pose(t + 1).centre - path.pose(t).centre);
    fastest = std::max(fastest, step);
  }
  EXPECT_LE(fastest, 0.5 * std::sqrt(2.0 + 1.0 / 9.0) + 1e-9);
  EXPECT_GT(fastest, 0.3);
  const cv::Matx33d r = path.pose(3.5).rotation;
  EXPECT_LT(cv::norm(r * r.t() - cv::Matx33d::eye()), 1e-12);
}

TEST(ValueNoise, IsSmoothBoundedAndSeeded) {
  const ValueNoise noise(11);
  const ValueNoise other(12);
  double largest_step = 0.0;
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double x = i * 0.013, y = 3.0 - i * 0.007;
    const double value = noise.fractal(x, y, 4, 0.5);
    ASSERT_GE(value, 0.0);
    ASSERT_LE(value, 1.0);
    largest_step = std::max(largest_step, std::abs(noise.at(x + 1e-3, y) - noise.at(x, y)));
    differs = differs || noise.at(x, y) != other.at(x, y);
  }
  EXPECT_LT(largest_step, 3e-3);
  for (int i = 0; i < 50; ++i) {
    const double x = 0.37 * i - 4.0, y = 0.21 * i + 1.0, h = 1e-6;
    double gradient[2];
    noise.fractal(x, y, 3, 0.5, gradient);
    EXPECT_NEAR(gradient[0],
                (noise.fractal(x + h, y, 3, 0.5) - noise.fractal(x - h, y, 3, 0.5)) / (2 * h),
                1e-6);
    EXPECT_NEAR(gradient[1],
                (noise.fractal(x, y + h, 3, 0.5) - noise.fractal(x, y - h, 3, 0.5)) / (2 * h),
                1e-6);
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(ValueNoise(11).at(0.3, 0.4), noise.at(0.3, 0.4));
}

TEST(SeededRandom, GivesTheSameNumbersForTheSameSeed) {
  SeededRandom a(99), b(99), c(100);
  const double first = a.uniform();
  EXPECT_EQ(first, b.uniform());
  EXPECT_NE(first, c.uniform());
  EXPECT_GE(first, 0.0);
  EXPECT_LT(first, 1.0);
}

// The generator and the noise are defined by integer arithmetic alone, so these values hold on
// every platform; a change here changes every synthetic video.
TEST(SeededRandom, OutputIsPinned) {
  SeededRandom random(2024);
  EXPECT_EQ(random.bits(), 11302035004393361974ull);
  EXPECT_EQ(ValueNoise(11).at(3.0, -7.0), 0.71681386324643381);
}

}  // namespace
}  // namespace tistsl::stages
