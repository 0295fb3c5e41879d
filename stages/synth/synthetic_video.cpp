#include "stages/synth/synthetic_video.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "stages/synth/camera_path.h"
#include "stages/synth/deforming_surface.h"
#include "stages/synth/tissue_texture.h"

namespace tistsl::stages {

namespace {

constexpr double kAmbient = 0.12;
constexpr double kShininess = 300.0;
constexpr double kHighlightLevel = 2.0;  // grey levels of specular light that count as highlight

SeededRandom validated_random(const SynthOptions& options) {
  validate_synth_options(options);
  return SeededRandom(options.seed);
}

// Where one view sees the scene from, and the light both views share.
struct View {
  cv::Matx33d rotation;  // camera-to-world
  cv::Vec3d eye;         // camera centre, world mm
  cv::Vec3d light;       // light position (the rig's centre), world mm
};

View left_view(const RigPose& pose, double baseline) {
  return {pose.rotation, pose.centre,
          pose.centre + pose.rotation * cv::Vec3d(0.5 * baseline, 0, 0)};
}

View right_view(const RigPose& pose, double baseline) {
  View view = left_view(pose, baseline);
  view.eye = pose.centre + pose.rotation * cv::Vec3d(baseline, 0, 0);
  return view;
}

}  // namespace

struct SyntheticVideo::Scene {
  Scene(const SynthOptions& options, double focal, SeededRandom random)
      : path(options, random),
        surface(options, max_ray_tangent(options, focal, path), random),
        texture(options, random.bits()),
        mid_depth(0.5 * (options.min_depth_mm + options.max_depth_mm)),
        focal(focal),
        cx(0.5 * (options.width - 1)),
        cy(0.5 * (options.height - 1)),
        baseline(options.baseline_mm),
        highlight_strength(options.highlight_strength) {}

  static double max_ray_tangent(const SynthOptions& options, double focal, const CameraPath& path) {
    const double corner = std::atan(0.5 * std::hypot(options.width, options.height) / focal);
    return std::tan(corner + path.max_tilt_rad());
  }

  cv::Vec3d ray(const View& view, int x, int y) const {
    return view.rotation * cv::Vec3d((x - cx) / focal, (y - cy) / focal, 1.0);
  }

  // Lambertian light with 1/r fall-off (mid depth = 1), shared by both views.
  double diffuse(const cv::Vec3d& point, const cv::Vec3d& normal, const View& view) const {
    const cv::Vec3d to_light = view.light - point;
    const double distance = cv::norm(to_light);
    const double cosine = std::max(0.0, normal.dot(to_light) / distance);
    return (kAmbient + (1.0 - kAmbient) * cosine) * mid_depth / distance;
  }

  // The smooth surface's normal tilted by the wet micro-relief: only highlights see it.
  cv::Vec3d wet_normal(const cv::Vec2d& material, const cv::Vec3d& normal) const {
    const cv::Vec2d slope = texture.wet_slope(material);
    return cv::normalize(normal + cv::Vec3d(slope[0], slope[1], 0.0));
  }

  // Blinn-Phong specular light in grey levels: depends on the eye, so it differs between views.
  // `normal` should carry the wet micro-relief (wet_normal).
  double specular(const cv::Vec3d& point, const cv::Vec3d& normal, const View& view) const {
    if (highlight_strength <= 0.0) return 0.0;
    const cv::Vec3d to_light = view.light - point;
    const double distance = cv::norm(to_light);
    const cv::Vec3d half = cv::normalize(to_light / distance + cv::normalize(view.eye - point));
    const double cosine = std::max(0.0, normal.dot(half));
    return 255.0 * highlight_strength * std::pow(cosine, kShininess) * mid_depth / distance;
  }

  cv::Vec3b shade(const cv::Vec2d& material, const cv::Vec3d& point, const cv::Vec3d& normal,
                  const View& view, double specular_light) const {
    const cv::Vec3d colour = texture.albedo(material) * (255.0 * diffuse(point, normal, view));
    return cv::Vec3b(cv::saturate_cast<uchar>(colour[0] + specular_light),
                     cv::saturate_cast<uchar>(colour[1] + specular_light),
                     cv::saturate_cast<uchar>(colour[2] + specular_light));
  }

  struct FrameSetup {
    bool has_next = false;  // flow is wanted
    RigPose pose, next;
    View left, right;
    SurfaceShape now, later;  // the surface at t and t + 1
  };

  // Colour, highlight, disparity and flow of the left pixel (x, y). `guess` carries the ray
  // parameter from pixel to pixel along a row, so the solver starts close to the root.
  void render_left(const FrameSetup& setup, int x, int y, double& guess, SynthFrame& frame) const {
    const SurfaceShape::Hit hit = setup.now.intersect(setup.left.eye, ray(setup.left, x, y), guess);
    guess = hit.ray_parameter;
    const cv::Vec2d m = hit.material;
    const auto [point, normal] = setup.now.point(m);
    const cv::Vec3d wet = wet_normal(m, normal);
    const double shine_left = specular(point, wet, setup.left);
    const double shine_right = specular(point, wet, setup.right);
    frame.left.at<cv::Vec3b>(y, x) = shade(m, point, normal, setup.left, shine_left);
    frame.highlight.at<uchar>(y, x) = std::max(shine_left, shine_right) > kHighlightLevel ? 255 : 0;
    // In the left camera; the right camera sees the point at the same y and at x - f B / Z.
    const cv::Vec3d camera = setup.pose.rotation.t() * (point - setup.pose.centre);
    const double disparity = focal * baseline / camera[2];
    const double match_x = focal * camera[0] / camera[2] + cx - disparity;
    frame.disparity.at<float>(y, x) = match_x >= 0.0 ? static_cast<float>(disparity) : 0.0f;
    if (!setup.has_next) return;
    // The same material point one frame later, seen by the left camera of that frame.
    const cv::Vec3d later = setup.next.rotation.t() * (setup.later.position(m) - setup.next.centre);
    frame.flow.at<cv::Vec2f>(y, x) =
        cv::Vec2f(static_cast<float>(focal * later[0] / later[2] + cx - x),
                  static_cast<float>(focal * later[1] / later[2] + cy - y));
  }

  void render_right(const FrameSetup& setup, int x, int y, double& guess, SynthFrame& frame) const {
    const SurfaceShape::Hit hit =
        setup.now.intersect(setup.right.eye, ray(setup.right, x, y), guess);
    guess = hit.ray_parameter;
    const cv::Vec2d m = hit.material;
    const auto [point, normal] = setup.now.point(m);
    frame.right.at<cv::Vec3b>(y, x) =
        shade(m, point, normal, setup.right, specular(point, wet_normal(m, normal), setup.right));
  }

  CameraPath path;
  DeformingSurface surface;
  TissueTexture texture;
  double mid_depth, focal, cx, cy, baseline, highlight_strength;
};

SyntheticVideo::SyntheticVideo(const SynthOptions& options)
    : options_(options),
      focal_px_(synth_focal_px(options)),
      scene_(std::make_shared<const Scene>(options, focal_px_, validated_random(options))) {}

double SyntheticVideo::relief_scale() const { return scene_->surface.relief_scale(); }

SynthFrame SyntheticVideo::render(int t) const {
  if (t < 0 || t >= options_.frames) {
    throw std::out_of_range("synthetic video: frame " + std::to_string(t) + " is outside [0, " +
                            std::to_string(options_.frames) + ")");
  }
  const Scene& scene = *scene_;
  Scene::FrameSetup setup;
  setup.has_next = t + 1 < options_.frames;
  setup.pose = scene.path.pose(t);
  setup.next = scene.path.pose(t + 1);
  setup.now = scene.surface.at(t);
  setup.later = scene.surface.at(t + 1);
  setup.left = left_view(setup.pose, scene.baseline);
  setup.right = right_view(setup.pose, scene.baseline);
  const int width = options_.width;
  SynthFrame frame;
  frame.left.create(options_.height, width, CV_8UC3);
  frame.right.create(options_.height, width, CV_8UC3);
  frame.disparity.create(options_.height, width, CV_32FC1);
  frame.highlight.create(options_.height, width, CV_8UC1);
  if (setup.has_next) frame.flow.create(options_.height, width, CV_32FC2);
  cv::parallel_for_(cv::Range(0, options_.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      // Every row starts afresh, so the frame does not depend on how rows are split up.
      double guess_left = std::numeric_limits<double>::quiet_NaN();
      double guess_right = guess_left;
      for (int x = 0; x < width; ++x) {
        scene.render_left(setup, x, y, guess_left, frame);
        scene.render_right(setup, x, y, guess_right, frame);
      }
    }
  });
  return frame;
}

StereoGeometry SyntheticVideo::geometry() const {
  StereoGeometry geometry;
  geometry.focal_px = focal_px_;
  geometry.baseline = options_.baseline_mm;
  geometry.units = "mm";
  const double cx = scene_->cx, cy = scene_->cy;
  // cv::stereoRectify's Q for equal principal points and T = (-B, 0, 0): Z = f B / d.
  geometry.Q = (cv::Mat_<double>(4, 4) << 1, 0, 0, -cx, 0, 1, 0, -cy, 0, 0, 0, focal_px_, 0, 0,
                1.0 / options_.baseline_mm, 0);
  return geometry;
}

cv::Mat SyntheticVideo::camera_matrix() const {
  return (cv::Mat_<double>(3, 3) << focal_px_, 0, scene_->cx, 0, focal_px_, scene_->cy, 0, 0, 1);
}

std::string synth_frame_name(int t) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%06d", t);
  return name;
}

namespace {

class SyntheticSequence final : public StereoSequence {
 public:
  explicit SyntheticSequence(const SynthOptions& options) : video_(options) {}

  const std::string& name() const override { return name_; }
  std::size_t size() const override { return static_cast<std::size_t>(video_.options().frames); }
  cv::Size image_size() const override { return video_.image_size(); }
  std::optional<StereoGeometry> geometry() const override { return video_.geometry(); }

  StereoFrame read(std::size_t i) override {
    if (i >= size()) {
      throw std::out_of_range("synthetic sequence: frame " + std::to_string(i) +
                              " is outside [0, " + std::to_string(size()) + ")");
    }
    SynthFrame rendered = video_.render(static_cast<int>(i));
    StereoFrame frame;
    frame.sequence = name_;
    frame.index = i;
    frame.name = synth_frame_name(static_cast<int>(i));
    frame.left = rendered.left;
    frame.right = rendered.right;
    frame.disparity = rendered.disparity;
    frame.flow = rendered.flow;
    return frame;
  }

 private:
  SyntheticVideo video_;
  std::string name_ = "synthetic";
};

}  // namespace

SequencePtr open_synthetic_sequence(const SynthOptions& options) {
  return std::make_unique<SyntheticSequence>(options);
}

}  // namespace tistsl::stages
