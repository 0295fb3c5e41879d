#include "tools/cli/convert_command.h"

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include "model/weight_storage.h"
#include "stages/network/network_loading.h"

namespace tistsl::tools {

namespace {

struct ConvertOptions {
  std::string in, out, storage = "int8", blend;
  double blend_weight = 0.1;
  // Inference options stored in the file's metadata (the weights' own defaults, which `infer`
  // flags override); negative = keep what `in` holds.
  double temporal_filter = -1.0, temporal_filter_px = -1.0;
};

void run_convert(const ConvertOptions& o) {
  const model::WeightStorage storage = model::parse_weight_storage(o.storage);
  std::map<std::string, std::string> set_metadata;
  if (o.temporal_filter >= 0.0) {
    set_metadata["temporal_filter"] = stages::exact_number_text(o.temporal_filter);
  }
  if (o.temporal_filter_px >= 0.0) {
    set_metadata["temporal_filter_px"] = stages::exact_number_text(o.temporal_filter_px);
  }
  if (o.blend.empty()) {
    model::convert_weight_file(o.in, o.out, storage, set_metadata);
  } else {
    model::blend_weight_files(o.in, o.blend, o.blend_weight, o.out, storage, set_metadata);
  }
  const auto mb = [](const std::string& path) {
    return static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  };
  std::cout << "wrote " << o.out << " (" << o.storage << ", " << mb(o.out) << " MB; " << o.in
            << " is " << mb(o.in) << " MB)";
  if (!o.blend.empty()) std::cout << ", blended " << o.blend_weight << " toward " << o.blend;
  for (const auto& [key, value] : set_metadata) std::cout << ", " << key << " " << value;
  std::cout << "\n";
}

}  // namespace

void add_convert_command(CLI::App& app) {
  auto options = std::make_shared<ConvertOptions>();
  CLI::App* command = app.add_subcommand("convert", "rewrite a weight file as f32, f16 or int8");
  command->add_option("--in", options->in, "weights to read (safetensors, any storage)")
      ->required()
      ->check(CLI::ExistingFile);
  command->add_option("--out", options->out, "weights to write (atomically)")->required();
  command
      ->add_option("--storage", options->storage,
                   "f32 | f16 | int8 (per-output-channel int8 convolution weights)")
      ->capture_default_str();
  CLI::Option* blend =
      command
          ->add_option("--blend", options->blend,
                       "weights of the same architecture to blend toward: (1 - w) * in + w * blend "
                       "(e.g. the source model, to give back some of what fine-tuning forgot)")
          ->check(CLI::ExistingFile);
  command->add_option("--blend-weight", options->blend_weight, "w, in [0, 1]")
      ->needs(blend)
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command
      ->add_option("--temporal-filter", options->temporal_filter,
                   "store this FVP/BVP temporal filter weight, 0..1, as the weights' own "
                   "(default: keep --in's)")
      ->check(CLI::Range(0.0, 1.0));
  command
      ->add_option("--temporal-filter-px", options->temporal_filter_px,
                   "store this temporal filter scale, px, as the weights' own (default: keep --in's)")
      ->check(CLI::Range(1e-3, 1e3));
  command->callback([options] { run_convert(*options); });
}

}  // namespace tistsl::tools
