#include "tools/cli/convert_command.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "model/weight_storage.h"

namespace tistsl::tools {

namespace {

struct ConvertOptions {
  std::string in, out, storage = "int8";
};

void run_convert(const ConvertOptions& o) {
  const model::WeightStorage storage = model::parse_weight_storage(o.storage);
  model::convert_weight_file(o.in, o.out, storage);
  const auto mb = [](const std::string& path) {
    return static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  };
  std::cout << "wrote " << o.out << " (" << o.storage << ", " << mb(o.out) << " MB; " << o.in
            << " is " << mb(o.in) << " MB)\n";
}

}  // namespace

void add_convert_command(CLI::App& app) {
  auto options = std::make_shared<ConvertOptions>();
  CLI::App* command = app.add_subcommand("convert", "rewrite a weight file as f32, f16 or int8");
  command->add_option("--in", options->in, "weights to read (safetensors, any storage)")
      ->required()
      ->check(CLI::ExistingFile);
  command->add_option("--out", options->out, "weights to write (atomically)")->required();
  command->add_option("--storage", options->storage,
                      "f32 | f16 | int8 (per-output-channel int8 convolution weights)")
      ->capture_default_str();
  command->callback([options] { run_convert(*options); });
}

}  // namespace tistsl::tools
