// `tistsl convert --in A.safetensors --out B.safetensors --storage f32|f16|int8`: rewrites a
// weight file in another storage (model/weight_storage.h), e.g. int8 for a file small enough to
// commit or ship. Any storage loads wherever weights are accepted (--weights, --init).
#pragma once

#include <CLI/CLI.hpp>

namespace tistsl::tools {

void add_convert_command(CLI::App& app);

}  // namespace tistsl::tools
