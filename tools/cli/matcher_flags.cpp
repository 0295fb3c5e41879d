#include "tools/cli/matcher_flags.h"

#include <torch/torch.h>

#include <filesystem>
#include <stdexcept>

#include "stages/network/network_loading.h"
#include "stages/network/precision.h"

namespace tistsl::tools {

void add_mode_option(CLI::App* c, stages::InferenceMode& mode,
                     const std::vector<stages::InferenceMode>& allowed, const std::string& reason) {
  std::string help;
  for (stages::InferenceMode m : allowed) {
    help += (help.empty() ? "" : " | ") + std::string(stages::inference_mode_name(m));
  }
  c->add_option_function<std::string>(
       "--mode",
       [&mode, allowed, reason](const std::string& name) {
         mode = stages::parse_inference_mode(name, "--mode", allowed, reason);
       },
       help + reason)
      ->default_str(stages::inference_mode_name(mode));
}

namespace {

// A flag whose text becomes a typed value as it is parsed: `parse` throws the flag's one error
// line, `name` gives the default's text back.
template <typename Value, typename Parse, typename Name>
void add_typed_option(CLI::App* c, const std::string& flag, Value& value, Parse parse, Name name,
                      const std::string& help) {
  c->add_option_function<std::string>(
       flag, [&value, parse](const std::string& text) { value = parse(text); }, help)
      ->default_str(name(value));
}

}  // namespace

void add_precision_option(CLI::App* c, stages::PrecisionChoice& precision) {
  add_typed_option(
      c, "--precision", precision,
      [](const std::string& text) { return stages::parse_precision_choice(text); },
      stages::precision_choice_name, "fp32 | bf16 | auto (bf16 where the device has it natively)");
}

void add_device_option(CLI::App* c, stages::DeviceChoice& device) {
  add_typed_option(
      c, "--device", device,
      [](const std::string& text) { return stages::parse_device_choice(text); },
      stages::device_choice_name, "cpu | cuda | cuda:N");
}

void add_matcher_option(CLI::App* c, stages::MatcherChoice& matcher) {
  add_typed_option(
      c, "--matcher", matcher,
      [](const std::string& text) { return stages::parse_matcher_choice(text, "--matcher"); },
      stages::matcher_choice_name,
      "tis | sgbm | a plugin's matcher; auto: tis with --weights or the embedded checkpoint, "
      "else sgbm");
}

void add_iters_option(CLI::App* c, int64_t& iters, const std::string& default_text) {
  c->add_option_function<int64_t>(
       "--iters",
       [&iters](int64_t value) {
         if (value < 1) {
           throw std::invalid_argument("--iters must be >= 1, got " + std::to_string(value));
         }
         iters = value;
       },
       "GRU iterations")
      ->default_str(default_text);
}

void add_matcher_flags(CLI::App* c, MatcherFlags& f, const MatcherFlagChoices& choices) {
  if (choices.matcher) add_matcher_option(c, f.matcher);
  // No CLI11 file check: the loader's error is the house's one line naming the file.
  auto* weights = c->add_option("--weights", f.weights,
                                "safetensors checkpoint (tis); default: the embedded checkpoint");
  c->add_flag("--random-weights", f.random_weights, "tis with seeded random weights (smoke run)")
      ->excludes(weights);
  c->add_option("--preset", f.preset, "tis architecture (official|small); default: from weights");
  add_mode_option(c, f.mode, choices.modes, choices.modes_reason);
  add_iters_option(c, f.iters, "12; 6 with --mode fvp");
  add_precision_option(c, f.precision);
  add_device_option(c, f.device);
  c->add_option("--temporal-filter", f.temporal_filter,
                "tis FVP/BVP: the temporal filter's weight, 0..1 (0 = the paper's modes; default: "
                "the weights' own)");
  c->add_option("--temporal-filter-px", f.temporal_filter_px,
                "tis FVP/BVP: the temporal filter's scale, px (default: the weights' own)");
}

std::string embedded_weights_path() {
  return std::string(TISTSL_SOURCE_DIR) + "/data/weights/tistsl_small_synthetic_int8.safetensors";
}

int64_t default_iters(stages::InferenceMode mode) {
  return mode == stages::InferenceMode::kForward ? 6 : 12;
}

MatcherFlags resolve_matcher_flags(MatcherFlags f) {
  if (f.iters == 0) f.iters = default_iters(f.mode);
  std::error_code error;
  const bool automatic = f.matcher.kind == stages::MatcherKind::kAuto;
  if ((automatic || f.matcher.network()) && f.weights.empty() && !f.random_weights &&
      std::filesystem::exists(embedded_weights_path(), error)) {
    f.weights = embedded_weights_path();
    f.embedded_weights = true;
  }
  if (automatic) {
    f.matcher =
        !f.weights.empty() || f.random_weights ? stages::network_matcher() : stages::sgbm_matcher();
  }
  f.precision_reason = "requested";
  if (!f.precision) {
    const bool gpu = f.device.gpu();
    const stages::Precision precision =
        stages::resolve_precision(f.precision, gpu ? torch::Device(torch::kCUDA) : torch::kCPU);
    f.precision = precision;
    f.precision_reason = precision == stages::Precision::kBFloat16
                             ? (gpu ? "auto: a GPU" : "auto: this CPU has native bf16")
                             : "auto: this CPU has no native bf16";
  }
  return f;
}

void apply_settings(const std::vector<std::string>& settings, stages::StageOptions& options) {
  for (const std::string& setting : settings) {
    const auto equals = setting.find('=');
    if (equals == std::string::npos || equals == 0) {
      throw std::invalid_argument("--set expects KEY=VALUE, got '" + setting + "'");
    }
    options.set(setting.substr(0, equals), setting.substr(equals + 1));
  }
}

stages::StageOptions matcher_stage_options(const MatcherFlags& f) {
  stages::StageOptions options{{"weights", f.weights},
                               {"random_weights", f.random_weights ? "true" : "false"},
                               {"preset", f.preset},
                               {"iters", std::to_string(f.iters)},
                               {"precision", stages::precision_choice_name(f.precision)},
                               {"device", stages::device_choice_name(f.device)},
                               {"mode", stages::inference_mode_name(f.mode)}};
  // Only when given, so that the weights' own values stay the default.
  const auto exact = stages::exact_number_text;
  if (f.temporal_filter != -1) options.set("temporal_filter", exact(f.temporal_filter));
  if (f.temporal_filter_px != -1) options.set("temporal_filter_px", exact(f.temporal_filter_px));
  return options;
}

}  // namespace tistsl::tools
