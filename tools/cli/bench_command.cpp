#include "tools/cli/bench_command.h"

#include <torch/torch.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "pipeline/inference_plan.h"
#include "pipeline/plugins.h"
#include "pipeline/report_json.h"
#include "pipeline/run_report.h"
#include "pipeline/thread_budget.h"

namespace tistsl::tools {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// Frames [0, count) of another sequence.
class FirstFrames : public stages::StereoSequence {
 public:
  FirstFrames(stages::SequencePtr inner, std::size_t count)
      : inner_(std::move(inner)), count_(count) {}
  const std::string& name() const override { return inner_->name(); }
  std::size_t size() const override { return count_; }
  cv::Size image_size() const override { return inner_->image_size(); }
  stages::StereoFrame read(std::size_t i) override {
    if (i >= count_) throw std::out_of_range("frame " + std::to_string(i) + " out of range");
    return inner_->read(i);
  }
  std::optional<stages::StereoGeometry> geometry() const override { return inner_->geometry(); }

 private:
  stages::SequencePtr inner_;
  std::size_t count_;
};

pipeline::InferencePlan make_plan(const BenchOptions& o, const std::string& out) {
  if (o.frames < 1) throw std::invalid_argument("--frames must be >= 1, got 0");
  pipeline::InferencePlan plan;
  plan.matcher = stages::matcher_choice_name(o.network.matcher);
  plan.mode = o.network.mode;
  plan.options = matcher_stage_options(o.network);
  plan.options.set("out", out);
  apply_settings(o.settings, plan.options);
  return plan;
}

// The matcher alone on frames already in memory, after `warmup` untimed calls: seconds per frame.
std::vector<double> time_matcher(stages::MatcherStage& matcher, stages::StereoSequence& source,
                                 std::size_t warmup) {
  std::vector<stages::StereoFrame> frames;
  for (std::size_t i = 0; i < source.size(); ++i) frames.push_back(source.read(i));
  const stages::SequenceInfo info{source.name(), frames.size(), source.image_size(),
                                  source.geometry()};
  matcher.begin(info);
  for (std::size_t i = 0; i < warmup; ++i) matcher.process(frames[i % frames.size()]);
  matcher.reset();
  std::vector<double> seconds;
  for (const stages::StereoFrame& frame : frames) {
    const auto start = Clock::now();
    matcher.process(frame);
    seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  return seconds;
}

// Everything the benchmark reports. matcher_busy_in_pipeline = the matcher's seconds inside the
// pipeline / the pipeline's wall time: 1 for a serial matcher means every other stage was hidden
// behind it, whatever the load of the machine did to the two phases.
nlohmann::json bench_json(const BenchOptions& o, const std::string& input,
                          stages::StereoSequence& sequence, const stages::MatcherStage& matcher,
                          const std::string& matcher_name, const std::vector<double>& seconds,
                          const pipeline::RunReport& report, int threads) {
  const pipeline::StageTiming matcher_only{matcher_name, "matcher", seconds};
  const double matcher_fps = seconds.size() / matcher_only.total();
  double busy = 0.0;
  for (const pipeline::StageTiming& t : report.stages) {
    if (t.kind == "matcher") busy += t.total();
  }
  return {
      {"input", input.empty() ? "synthetic" : input},
      {"width", sequence.image_size().width},
      {"height", sequence.image_size().height},
      {"matcher", matcher_name},
      {"summary", matcher.summary()},
      {"mode", matcher.temporal() ? stages::inference_mode_name(o.network.mode) : "ip"},
      {"iters", o.network.iters},
      {"precision", stages::precision_choice_name(o.network.precision)},
      {"precision_reason", o.network.precision_reason},
      {"weights", o.network.weights},
      {"device", stages::device_choice_name(o.network.device)},
      {"threads", threads},
      {"frames", report.frames},
      {"warmup", o.warmup},
      {"matcher_only",
       {{"fps", matcher_fps}, {"median_s", matcher_only.median()}, {"p90_s", matcher_only.p90()}}},
      {"pipeline", pipeline::report_json(report)},
      {"pipeline_to_matcher", report.fps() / matcher_fps},
      {"matcher_busy_in_pipeline", report.seconds > 0.0 ? busy / report.seconds : 0.0},
      {"peak_rss_mb", pipeline::peak_rss_mb()}};
}

void print_table(const nlohmann::json& j) {
  const auto line = [](const std::string& key, const std::string& value) {
    std::cout << std::left << std::setw(22) << key << value << "\n";
  };
  line("input", j["input"].get<std::string>() + " (" + std::to_string(j["width"].get<int>()) + "x" +
                    std::to_string(j["height"].get<int>()) + ")");
  line("matcher", j["matcher"].get<std::string>() + " (" + j["summary"].get<std::string>() + ")");
  line("mode / iters", j["mode"].get<std::string>() + " / " + j["iters"].dump());
  line("precision / threads", j["precision"].get<std::string>() + " / " + j["threads"].dump());
  line("frames (warm-up)", j["frames"].dump() + " (" + j["warmup"].dump() + ")");
  line("matcher-only fps", j["matcher_only"]["fps"].dump());
  line("pipeline fps", j["pipeline"]["fps"].dump());
  line("pipeline / matcher", j["pipeline_to_matcher"].dump());
  line("matcher busy", j["matcher_busy_in_pipeline"].dump() + " of the pipeline's wall time");
  line("peak memory MiB", j["peak_rss_mb"].dump());
  std::cout << std::left << std::setw(24) << "stage" << std::setw(14) << "kind" << std::setw(8)
            << "calls" << std::setw(14) << "median_s"
            << "p90_s\n";
  for (const auto& s : j["pipeline"]["stages"]) {
    std::cout << std::left << std::setw(24) << s["name"].get<std::string>() << std::setw(14)
              << s["kind"].get<std::string>() << std::setw(8) << s["calls"].dump() << std::setw(14)
              << s["median_s"].get<double>() << s["p90_s"].get<double>() << "\n";
  }
}

}  // namespace

std::string default_bench_input() {
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("TISTSL_SHARED_DIR")) roots.emplace_back(env);
  roots.push_back(fs::path(TISTSL_SOURCE_DIR).parent_path() / "shared");
  for (const fs::path& root : roots) {
    const fs::path video = root / "data" / "real_video_1280x720";
    if (fs::is_directory(video)) return video.string();
  }
  return "";
}

void run_bench(const BenchOptions& given, pipeline::StageRegistry& registry) {
  BenchOptions o = given;
  o.network = resolve_matcher_flags(given.network);
  for (const std::string& plugin : o.plugins) pipeline::load_plugin(registry, plugin);
  pipeline::ThreadBudget budget(o.threads);
  torch::manual_seed(0);
  const bool scratch = o.out.empty();
  const std::string out =
      scratch ? (fs::temp_directory_path() / ("tistsl-bench-" + std::to_string(getpid()))).string()
              : o.out;
  pipeline::InferencePlan plan = make_plan(o, out);
  const std::string input = o.input.empty() ? default_bench_input() : o.input;
  const std::string source_name = input.empty() ? "synthetic" : o.source;
  const auto open = [&] {
    stages::SequencePtr s = registry.create_source(source_name, input, plan.options);
    const std::size_t count = std::min(o.frames, s->size());
    if (count == 0) throw std::runtime_error("bench input '" + input + "': no frames");
    return std::make_unique<FirstFrames>(std::move(s), count);
  };
  auto sequence = open();
  pipeline::InferenceStages stages =
      pipeline::assemble_stages(registry, plan, sequence->geometry().has_value());
  const std::vector<double> matcher_seconds =
      time_matcher(*stages.matcher.stage, *sequence, o.warmup);
  sequence = open();  // the pipeline decodes its frames itself
  const pipeline::RunReport report = pipeline::run_online(*sequence, stages, plan.graph);
  if (scratch) fs::remove_all(out);
  const nlohmann::json j = bench_json(o, input, *sequence, *stages.matcher.stage, plan.matcher,
                                      matcher_seconds, report, budget.threads());
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    print_table(j);
  }
}

namespace {

void add_options(CLI::App* c, const std::shared_ptr<BenchOptions>& o) {
  c->add_option("input", o->input, "video directory (default: the real video, else synthetic)");
  c->add_option("--source", o->source, "source stage")->capture_default_str();
  add_matcher_flags(c, o->network,
                    {true,
                     {stages::InferenceMode::kImage, stages::InferenceMode::kForward},
                     " (bench runs the online graph)"});
  c->add_option("--threads", o->threads, "threads (0 = all cores)")->capture_default_str();
  c->add_option("--frames", o->frames, "timed frames")->capture_default_str();
  c->add_option("--warmup", o->warmup, "untimed matcher calls first")->capture_default_str();
  c->add_option("--plugin", o->plugins, "stage plugin (shared library); repeatable");
  c->add_option("--set", o->settings, "stage option KEY=VALUE; repeatable");
  c->add_option("--out", o->out, "keep the pipeline's outputs here");
  c->add_flag("--json", o->json, "print one JSON object");
}

}  // namespace

void add_bench_command(CLI::App& bench, pipeline::StageRegistry& registry) {
  auto o = std::make_shared<BenchOptions>();
  add_options(&bench, o);
  CLI::App* command =
      bench.add_subcommand("pipeline", "matcher-only and whole-pipeline throughput (the default)");
  add_options(command, o);
  command->callback([o, &registry] { run_bench(*o, registry); });
  // `tistsl bench` alone runs the pipeline benchmark; with a subcommand, that subcommand runs.
  bench.callback([o, &registry, &bench] {
    if (bench.get_subcommands().empty()) run_bench(*o, registry);
  });
}

}  // namespace tistsl::tools
