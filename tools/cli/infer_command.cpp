#include "tools/cli/infer_command.h"

#include <torch/torch.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "pipeline/inference_plan.h"
#include "pipeline/plugins.h"
#include "pipeline/report_json.h"
#include "pipeline/thread_budget.h"
#include "stages/eval/disparity_metrics.h"
#include "stages/io/binary_file.h"
#include "stages/network/precision.h"
#include "stages/post/writers.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

stages::StageOptions stage_options(const InferOptions& o) {
  stages::StageOptions s = matcher_stage_options(o.network);
  const std::pair<const char*, std::string> input_and_output[] = {
      {"out", o.out},
      {"first", std::to_string(o.first)},
      {"last", std::to_string(o.last)},
      {"stride", std::to_string(o.stride)},
      {"layout", o.layout},
      {"calibration", o.calibration},
      {"rectify", o.no_rectify ? "false" : "true"},
      {"png16", o.png16 ? "true" : "false"},
      {"fps", std::to_string(o.fps)},
      {"stcfm.eps", std::to_string(o.eps)},
      {"stcfm.tau", std::to_string(o.tau)}};
  for (const auto& [key, value] : input_and_output) s.set(key, value);
  apply_settings(o.settings, s);
  return s;
}

bool bidirectional(stages::InferenceMode mode) {
  return mode == stages::InferenceMode::kBidirectional;
}

pipeline::InferencePlan make_plan(const InferOptions& o) {
  pipeline::InferencePlan plan;
  plan.matcher = stages::matcher_choice_name(o.network.matcher);
  plan.mode = o.network.mode;
  plan.transforms = o.transforms;
  plan.post = o.post;
  plan.vis_frames = !o.no_vis;
  plan.video = !o.no_video;
  plan.point_cloud = o.ply;
  plan.progress = true;
  plan.progress_terminal = isatty(fileno(stderr)) != 0;
  plan.progress_out = &std::cerr;
  plan.options = stage_options(o);
  plan.graph.window = o.window;
  plan.graph.max_in_flight =
      o.max_in_flight > 0 ? o.max_in_flight : (bidirectional(o.network.mode) ? 2 * o.window : 4);
  plan.graph.st_cfm = stages::st_cfm_options_from(plan.options);
  return plan;
}

std::string resolve_input(const InferOptions& o) {
  if (!o.input.empty()) return o.input;
  if (o.source != "directory") {
    throw std::invalid_argument("INPUT is required with --source " + o.source);
  }
  const std::string sample = sample_video_dir();
  if (!fs::is_directory(sample)) {
    throw std::runtime_error("no INPUT given and the embedded sample '" + sample +
                             "' is missing: pass a video directory, or generate the sample with "
                             "`tistsl synth --out " +
                             sample + "`");
  }
  return sample;
}

// Collects the frame names in order for run.json.
class NameLog : public stages::SinkStage {
 public:
  explicit NameLog(std::shared_ptr<std::vector<std::string>> names) : names_(std::move(names)) {}
  stages::Concurrency concurrency() const override { return stages::Concurrency::kSerial; }
  void consume(const stages::FrameResult& r) override {
    names_->push_back(stages::output_name(r.frame));
  }

 private:
  std::shared_ptr<std::vector<std::string>> names_;
};

// EPE and bad-3 over the frames that carry ground truth (CODD protocol: every valid ground-truth
// pixel counts, a hole in the estimate included), and the share of them the matcher estimated.
class GroundTruthScore : public stages::SinkStage {
 public:
  stages::Concurrency concurrency() const override { return stages::Concurrency::kSerial; }
  void consume(const stages::FrameResult& r) override {
    if (r.frame.disparity.empty()) return;
    const stages::FrameErrors e = stages::codd_frame_errors(r.disparity, r.frame.disparity);
    if (e.pixels == 0) return;
    ++frames_;
    pixels_ += e.pixels;
    epe_sum_ += e.epe_px * e.pixels;
    bad3_sum_ += e.bad3_pct * e.pixels;
    estimated_ += cv::countNonZero((r.frame.disparity > 0) & (r.disparity > 0));
  }
  nlohmann::json json() const {
    if (frames_ == 0) return nullptr;
    return {{"frames", frames_},
            {"epe_px", epe_sum_ / pixels_},
            {"bad3_pct", bad3_sum_ / pixels_},
            {"estimated_pct", 100.0 * estimated_ / pixels_}};
  }

 private:
  std::size_t frames_ = 0, pixels_ = 0, estimated_ = 0;
  double epe_sum_ = 0.0, bad3_sum_ = 0.0;
};

nlohmann::json run_json(const InferOptions& o, const pipeline::InferencePlan& plan,
                        const std::string& input, stages::StereoSequence& sequence,
                        const pipeline::InferenceStages& stages, const pipeline::RunReport& report,
                        const std::vector<std::string>& names, const nlohmann::json& truth,
                        int threads) {
  nlohmann::json post = nlohmann::json::array(), sinks = nlohmann::json::array();
  for (const auto& p : stages.post) post.push_back(p.name);
  for (const auto& s : stages.sinks) sinks.push_back(s.name);
  return {{"tistsl", "infer"},
          {"input",
           {{"path", input},
            {"source", o.source},
            {"sequence", sequence.name()},
            {"width", sequence.image_size().width},
            {"height", sequence.image_size().height},
            {"frames", names}}},
          {"calibration", pipeline::geometry_json(sequence.geometry())},
          {"matcher",
           {{"name", plan.matcher},
            {"summary", stages.matcher.stage->summary()},
            {"mode", stages::inference_mode_name(plan.mode)},
            {"iters", o.network.iters},
            {"precision", stages::precision_choice_name(o.network.precision)},
            {"precision_reason", o.network.precision_reason},
            {"device", stages::device_choice_name(o.network.device)},
            {"weights", o.network.weights},
            {"preset", o.network.preset}}},
          {"stages", {{"transforms", plan.transforms}, {"post", post}, {"sinks", sinks}}},
          {"graph",
           {{"max_in_flight", plan.graph.max_in_flight},
            {"window", plan.graph.window},
            {"threads", threads},
            {"torch_threads", torch::get_num_threads()}}},
          {"st_cfm", {{"eps", plan.graph.st_cfm.eps}, {"tau", plan.graph.st_cfm.tau}}},
          {"options", plan.options.values()},
          {"ground_truth", truth},
          {"timings", pipeline::report_json(report)}};
}

void print_start(const InferOptions& given, const InferOptions& o,
                 const pipeline::InferencePlan& plan, const std::string& input,
                 stages::StereoSequence& sequence, const stages::MatcherStage& matcher) {
  std::cout << "input: " << input << " (" << sequence.size() << " frames, "
            << sequence.image_size().width << "x" << sequence.image_size().height
            << (sequence.geometry() ? ", calibrated" : ", no calibration: no depth") << ")\n"
            << "matcher: " << plan.matcher << " (" << matcher.summary() << "), mode "
            << stages::inference_mode_name(plan.mode)
            << (o.network.embedded_weights
                    ? "; the embedded checkpoint (trained on synthetic video only), since no "
                      "--weights were given"
                : given.network.matcher.kind == stages::MatcherKind::kAuto &&
                        o.network.matcher.kind == stages::MatcherKind::kSgbm
                    ? "; chosen because no --weights were given"
                    : "")
            << "\n";
  if (o.network.matcher.kind != stages::MatcherKind::kSgbm) {
    std::cout << "precision: " << stages::precision_choice_name(o.network.precision) << " ("
              << o.network.precision_reason << ")\n";
  }
}

void print_done(const InferOptions& o, const pipeline::RunReport& report,
                const nlohmann::json& truth) {
  std::cout << "wrote " << report.frames << " frames to " << o.out << " in " << std::fixed
            << std::setprecision(2) << report.seconds << " s (" << report.fps()
            << " fps), run.json\n";
  if (truth.is_null()) return;
  std::cout << "ground truth (" << truth["frames"] << " frames): EPE "
            << truth["epe_px"].get<double>() << " px, bad-3 " << truth["bad3_pct"].get<double>()
            << " %, " << truth["estimated_pct"].get<double>() << " % of pixels estimated\n";
}

}  // namespace

std::string sample_video_dir() { return std::string(TISTSL_SOURCE_DIR) + "/data/sample_video"; }

void run_infer(const InferOptions& o, pipeline::StageRegistry& registry) {
  for (const std::string& plugin : o.plugins) pipeline::load_plugin(registry, plugin);
  const std::string input = resolve_input(o);
  stages::SequencePtr sequence = registry.create_source(o.source, input, stage_options(o));
  run_infer_on(o, registry, *sequence, input);
}

void run_infer_on(const InferOptions& given, pipeline::StageRegistry& registry,
                  stages::StereoSequence& sequence, const std::string& input) {
  InferOptions o = given;
  o.network = resolve_matcher_flags(given.network);  // the automatic values filled in
  pipeline::ThreadBudget budget(o.threads);
  torch::manual_seed(0);  // random-weight smoke runs are reproducible
  pipeline::InferencePlan plan = make_plan(o);
  if (sequence.size() == 0) {
    throw std::runtime_error("input '" + input + "': no frames in the chosen range");
  }
  // The two branches of the bidirectional graph run at once: each gets half of the cores.
  if (bidirectional(plan.mode)) torch::set_num_threads(std::max(1, budget.threads() / 2));
  pipeline::InferenceStages stages =
      pipeline::assemble_stages(registry, plan, sequence.geometry().has_value());
  auto names = std::make_shared<std::vector<std::string>>();
  stages.sinks.push_back({"names", std::make_unique<NameLog>(names)});
  auto score = std::make_unique<GroundTruthScore>();
  const GroundTruthScore& truth = *score;
  stages.sinks.push_back({"ground_truth", std::move(score)});
  print_start(given, o, plan, input, sequence, *stages.matcher.stage);
  fs::create_directories(o.out);
  const pipeline::RunReport report = pipeline::run_inference(sequence, stages, plan);
  const std::string text =
      run_json(o, plan, input, sequence, stages, report, *names, truth.json(), budget.threads())
          .dump(2) +
      "\n";
  const std::string path = (fs::path(o.out) / "run.json").string();
  stages::write_binary_file_atomic(path, "JSON", text.data(), text.size());
  print_done(o, report, truth.json());
}

void add_infer_command(CLI::App& app, pipeline::StageRegistry& registry) {
  auto o = std::make_shared<InferOptions>();
  CLI::App* c = app.add_subcommand("infer", "disparity, depth and confidence of a stereo video");
  c->add_option("input", o->input, "video directory or dataset root (default: the sample)");
  c->add_option("--out", o->out, "run directory")->capture_default_str();
  c->add_option("--source", o->source, "source stage (see `tistsl stages`)")->capture_default_str();
  add_matcher_flags(c, o->network, {});
  c->add_option("--threads", o->threads, "threads (0 = all cores)")->capture_default_str();
  c->add_option("--plugin", o->plugins, "stage plugin (shared library); repeatable");
  c->add_option("--transform", o->transforms, "frame transform stage; repeatable, in order");
  c->add_option("--post", o->post, "extra post-process stage; repeatable, in order");
  c->add_option("--set", o->settings, "stage option KEY=VALUE; repeatable");
  c->add_option("--first", o->first, "first frame")->capture_default_str();
  c->add_option("--last", o->last, "one past the last frame (0 = end)")->capture_default_str();
  c->add_option("--stride", o->stride, "every stride-th frame")->capture_default_str();
  c->add_option("--layout", o->layout, "stacked video: none | top-bottom | side-by-side")
      ->capture_default_str();
  c->add_option("--calibration", o->calibration,
                "calibration file (default: INPUT/calibration.yaml)");
  c->add_flag("--no-rectify", o->no_rectify, "do not rectify with the calibration");
  c->add_option("--window", o->window, "bidirectional: frames per window")->capture_default_str();
  c->add_option("--max-in-flight", o->max_in_flight, "frames in flight (0 = 4, offline 2*window)")
      ->capture_default_str();
  c->add_option("--eps", o->eps, "ST-CFM sharpness (1/px)")->capture_default_str();
  c->add_option("--tau", o->tau, "ST-CFM threshold (px)")->capture_default_str();
  c->add_flag("--png16", o->png16, "also write disparity/NAME.png (KITTI PNG16)");
  c->add_flag("--ply", o->ply, "also write pointcloud/NAME.ply (calibrated input)");
  c->add_flag("--no-vis", o->no_vis, "no vis/NAME.png pictures");
  c->add_flag("--no-video", o->no_video, "no vis/video.mp4");
  c->add_option("--fps", o->fps, "video frame rate")->capture_default_str();
  c->callback([o, &registry] { run_infer(*o, registry); });
}

}  // namespace tistsl::tools
