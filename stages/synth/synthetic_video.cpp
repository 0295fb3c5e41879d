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
#include "stages/synth/instruments.h"
#include "stages/synth/sensor_model.h"
#include "stages/synth/smoke.h"
#include "stages/synth/tissue_texture.h"

namespace tistsl::stages {

namespace {

constexpr double kShininess = 300.0;
constexpr double kMetalShininess = 60.0;
constexpr double kHighlightLevel = 2.0;  // grey levels of specular light that count as highlight
// Independent streams for the realism options, so that switching one on keeps the scene.
constexpr uint64_t kInstrumentStream = 0x494E5354ull;
constexpr uint64_t kSmokeStream = 0x534D4F4Bull;
constexpr uint64_t kSensorStream = 0x53454E53ull;
constexpr uint64_t kLightStream = 0x4C494748ull;

SeededRandom validated_random(const SynthOptions& options) {
  validate_synth_options(options);
  return SeededRandom(options.seed);
}

// The lighting families (SynthOptions::lighting): light colour (BGR) and ambient share.
struct Lighting {
  cv::Vec3d tint;
  double ambient;
};

Lighting lighting_of(const std::string& name) {
  if (name == "warm") return {{0.80, 0.93, 1.0}, 0.08};
  if (name == "cool") return {{1.0, 0.96, 0.86}, 0.15};
  return {{1.0, 1.0, 1.0}, 0.12};  // white
}

// Where one view sees the scene from, and the light both views share.
struct View {
  cv::Matx33d rotation;  // camera-to-world
  cv::Vec3d eye;         // camera centre, world mm
  cv::Vec3d light;       // light position, world mm
  cv::Vec3d eye_camera;  // camera centre in left camera coordinates, mm
};

// The light sits at the rig's centre, offset by `light_offset` (rig frame, mm).
View left_view(const RigPose& pose, double baseline, const cv::Vec3d& light_offset) {
  return {pose.rotation, pose.centre,
          pose.centre + pose.rotation * (cv::Vec3d(0.5 * baseline, 0, 0) + light_offset),
          cv::Vec3d(0, 0, 0)};
}

View right_view(const RigPose& pose, double baseline, const cv::Vec3d& light_offset) {
  View view = left_view(pose, baseline, light_offset);
  view.eye = pose.centre + pose.rotation * cv::Vec3d(baseline, 0, 0);
  view.eye_camera = cv::Vec3d(baseline, 0, 0);
  return view;
}

}  // namespace

struct SyntheticVideo::Scene {
  Scene(const SynthOptions& options, double focal, SeededRandom random)
      : path(options, random),
        surface(options, max_ray_tangent(options, focal, path), random),
        texture(options, random.bits()),
        instruments(options, focal, options.seed ^ kInstrumentStream),
        smoke(options, options.seed ^ kSmokeStream),
        sensor(options, options.seed ^ kSensorStream),
        lighting(lighting_of(options.lighting)),
        mid_depth(0.5 * (options.min_depth_mm + options.max_depth_mm)),
        focal(focal),
        cx(0.5 * (options.width - 1)),
        cy(0.5 * (options.height - 1)),
        baseline(options.baseline_mm),
        highlight_strength(options.highlight_strength) {
    SeededRandom light_random(options.seed ^ kLightStream);
    for (int axis = 0; axis < 2; ++axis) {
      light_omega[axis] = 2.0 * 3.14159265358979323846 / light_random.uniform(16.0, 40.0);
      light_phase[axis] = light_random.uniform(0.0, 2.0 * 3.14159265358979323846);
    }
    light_motion = options.light_motion_mm;
  }

  static double max_ray_tangent(const SynthOptions& options, double focal, const CameraPath& path) {
    const double corner = std::atan(0.5 * std::hypot(options.width, options.height) / focal);
    return std::tan(corner + path.max_tilt_rad());
  }

  cv::Vec3d camera_ray(int x, int y) const { return {(x - cx) / focal, (y - cy) / focal, 1.0}; }

  cv::Vec3d light_offset(double t) const {
    return light_motion * cv::Vec3d(std::sin(light_omega[0] * t + light_phase[0]),
                                    std::sin(light_omega[1] * t + light_phase[1]), 0.0);
  }

  // Lambertian light with 1/r fall-off (mid depth = 1), shared by both views.
  double diffuse(const cv::Vec3d& point, const cv::Vec3d& normal, const cv::Vec3d& light) const {
    const cv::Vec3d to_light = light - point;
    const double distance = cv::norm(to_light);
    const double cosine = std::max(0.0, normal.dot(to_light) / distance);
    return (lighting.ambient + (1.0 - lighting.ambient) * cosine) * mid_depth / distance;
  }

  // The smooth surface's normal tilted by the wet micro-relief: only highlights see it.
  cv::Vec3d wet_normal(const cv::Vec2d& material, const cv::Vec3d& normal) const {
    const cv::Vec2d slope = texture.wet_slope(material);
    return cv::normalize(normal + cv::Vec3d(slope[0], slope[1], 0.0));
  }

  // Blinn-Phong specular light in grey levels: depends on the eye, so it differs between views.
  double specular(const cv::Vec3d& point, const cv::Vec3d& normal, const cv::Vec3d& light,
                  const cv::Vec3d& eye, double shininess, double strength) const {
    if (strength <= 0.0) return 0.0;
    const cv::Vec3d to_light = light - point;
    const double distance = cv::norm(to_light);
    const cv::Vec3d half = cv::normalize(to_light / distance + cv::normalize(eye - point));
    const double cosine = std::max(0.0, normal.dot(half));
    return 255.0 * strength * std::pow(cosine, shininess) * mid_depth / distance;
  }

  cv::Vec3d tinted(const cv::Vec3d& albedo, double diffuse_light, double specular_light) const {
    cv::Vec3d colour;
    for (int c = 0; c < 3; ++c) {
      colour[c] = (albedo[c] * (255.0 * diffuse_light) + specular_light) * lighting.tint[c];
    }
    return colour;
  }

  struct FrameSetup {
    double time = 0.0;
    bool truth = true;      // disparity, flow and masks wanted (else colour only)
    bool has_next = false;  // flow is wanted
    RigPose pose, next;
    View left, right;
    SurfaceShape now, later;  // the surface at t and t + 1
    std::vector<InstrumentPose> tools_now, tools_later;
  };

  FrameSetup setup(double t, bool truth, bool has_next) const {
    FrameSetup s;
    s.time = t;
    s.truth = truth;
    s.has_next = truth && has_next;
    s.pose = path.pose(t);
    s.now = surface.at(t);
    s.left = left_view(s.pose, baseline, light_offset(t));
    s.right = right_view(s.pose, baseline, light_offset(t));
    s.tools_now = instruments.at(t);
    if (s.has_next) {
      s.next = path.pose(t + 1);
      s.later = surface.at(t + 1);
      s.tools_later = instruments.at(t + 1);
    }
    return s;
  }

  // What one ray sees: the tissue, or an instrument in front of it.
  struct Sample {
    cv::Vec3d colour;
    double shine = 0.0;  // specular light, the larger of this view's and `other`'s (trace)
    bool on_tool;
    std::optional<InstrumentHit> tool;
    cv::Vec2d material;  // tissue point when !on_tool
    cv::Vec3d camera;    // the point in left camera coordinates
  };

  // `other`: the view whose specular light of the same point also counts for the highlight mask;
  // nullptr when no mask is wanted (the right view, colour-only passes), which skips that term.
  Sample trace(const FrameSetup& s, const View& view, const View* other, int x, int y,
               double& guess) const {
    const cv::Vec3d ray_camera = camera_ray(x, y);
    const SurfaceShape::Hit hit = s.now.intersect(view.eye, view.rotation * ray_camera, guess);
    guess = hit.ray_parameter;
    Sample sample{};
    sample.material = hit.material;
    const auto [point, normal] = s.now.point(hit.material);
    sample.camera = s.pose.rotation.t() * (point - s.pose.centre);
    sample.tool = instruments.intersect(s.tools_now, view.eye_camera, ray_camera);
    sample.on_tool = sample.tool && sample.tool->point[2] < sample.camera[2];
    if (sample.on_tool) {
      const InstrumentHit& tool = *sample.tool;
      const cv::Vec3d light = s.pose.rotation.t() * (view.light - s.pose.centre);
      const double strength = 0.6 * std::max(highlight_strength, 0.0);
      const double shine =
          specular(tool.point, tool.normal, light, view.eye_camera, kMetalShininess, strength);
      sample.colour =
          tinted(instruments.albedo(tool.local), diffuse(tool.point, tool.normal, light), shine);
      sample.shine = shine;
      if (other) {
        sample.shine = std::max(shine, specular(tool.point, tool.normal, light, other->eye_camera,
                                                kMetalShininess, strength));
      }
      sample.camera = tool.point;
    } else {
      const cv::Vec3d wet = wet_normal(hit.material, normal);
      const double shine =
          specular(point, wet, view.light, view.eye, kShininess, highlight_strength);
      sample.colour =
          tinted(texture.albedo(hit.material), diffuse(point, normal, view.light), shine);
      sample.shine = shine;
      if (other) {
        sample.shine = std::max(
            shine, specular(point, wet, other->light, other->eye, kShininess, highlight_strength));
      }
    }
    if (smoke.active()) {
      const double alpha =
          smoke.opacity(s.pose.rotation, s.pose.centre, view.eye_camera, ray_camera, s.time);
      const cv::Vec3d haze = tinted(cv::Vec3d(0.75, 0.75, 0.75), 1.0, 0.0);
      sample.colour = (1.0 - alpha) * sample.colour + alpha * haze;
    }
    return sample;
  }

  // Colour (radiance), highlight, disparity, flow and masks of the left pixel (x, y). `guess`
  // carries the ray parameter from pixel to pixel along a row, so the solver starts close.
  void render_left(const FrameSetup& s, int x, int y, double& guess, SynthFrame& frame,
                   cv::Mat& radiance) const {
    const Sample sample = trace(s, s.left, s.truth ? &s.right : nullptr, x, y, guess);
    radiance.at<cv::Vec3d>(y, x) = sample.colour;
    if (!s.truth) return;
    frame.highlight.at<uchar>(y, x) = sample.shine > kHighlightLevel ? 255 : 0;
    frame.instrument.at<uchar>(y, x) = sample.on_tool ? 255 : 0;
    frame.low_texture.at<uchar>(y, x) =
        !sample.on_tool && texture.flatness(sample.material) > 0.5 ? 255 : 0;
    // The right camera sees the point at the same y and at x - f B / Z.
    const cv::Vec3d& camera = sample.camera;
    const double disparity = focal * baseline / camera[2];
    const double match_x = focal * camera[0] / camera[2] + cx - disparity;
    frame.disparity.at<float>(y, x) = match_x >= 0.0 ? static_cast<float>(disparity) : 0.0f;
    if (!s.has_next) return;
    // The same point one frame later, seen by the left camera of that frame.
    const cv::Vec3d later =
        sample.on_tool ? Instruments::moved(*sample.tool, s.tools_later[sample.tool->index])
                       : s.next.rotation.t() * (s.later.position(sample.material) - s.next.centre);
    frame.flow.at<cv::Vec2f>(y, x) =
        cv::Vec2f(static_cast<float>(focal * later[0] / later[2] + cx - x),
                  static_cast<float>(focal * later[1] / later[2] + cy - y));
  }

  void render_right(const FrameSetup& s, int x, int y, double& guess, SynthFrame& frame,
                    cv::Mat& radiance) const {
    const Sample sample = trace(s, s.right, nullptr, x, y, guess);
    radiance.at<cv::Vec3d>(y, x) = sample.colour;
    if (s.truth) frame.right_instrument.at<uchar>(y, x) = sample.on_tool ? 255 : 0;
  }

  void render_pass(const FrameSetup& s, SynthFrame& frame, cv::Mat& left, cv::Mat& right) const {
    cv::parallel_for_(cv::Range(0, left.rows), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        // Every row starts afresh, so the frame does not depend on how rows are split up.
        double guess_left = std::numeric_limits<double>::quiet_NaN();
        double guess_right = guess_left;
        for (int x = 0; x < left.cols; ++x) {
          render_left(s, x, y, guess_left, frame, left);
          render_right(s, x, y, guess_right, frame, right);
        }
      }
    });
  }

  CameraPath path;
  DeformingSurface surface;
  TissueTexture texture;
  Instruments instruments;
  Smoke smoke;
  SensorModel sensor;
  Lighting lighting;
  double mid_depth, focal, cx, cy, baseline, highlight_strength;
  double light_motion = 0.0, light_omega[2]{}, light_phase[2]{};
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
  const int width = options_.width, height = options_.height;
  const bool has_next = t + 1 < options_.frames;
  SynthFrame frame;
  frame.disparity.create(height, width, CV_32FC1);
  frame.highlight.create(height, width, CV_8UC1);
  frame.instrument.create(height, width, CV_8UC1);
  frame.right_instrument.create(height, width, CV_8UC1);
  frame.low_texture.create(height, width, CV_8UC1);
  if (has_next) frame.flow.create(height, width, CV_32FC2);
  cv::Mat left(height, width, CV_64FC3), right(height, width, CV_64FC3);
  scene.render_pass(scene.setup(t, true, has_next), frame, left, right);
  if (options_.motion_blur > 0.0) {
    // The shutter stays open around t: the colour is the mean of sub-frame renders, the ground
    // truth that of time t (the middle of the exposure).
    cv::Mat sum_left = cv::Mat::zeros(height, width, CV_64FC3), sum_right = sum_left.clone();
    const int n = options_.blur_samples;
    for (int k = 0; k < n; ++k) {
      const double dt = options_.motion_blur * (static_cast<double>(k) / (n - 1) - 0.5);
      scene.render_pass(scene.setup(t + dt, false, false), frame, left, right);
      sum_left += left;
      sum_right += right;
    }
    left = sum_left / n;
    right = sum_right / n;
  }
  frame.left = scene.sensor.expose(left, t, 0);
  frame.right = scene.sensor.expose(right, t, 1);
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
