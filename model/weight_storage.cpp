#include "model/weight_storage.h"

#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "model/safetensors.h"

namespace tistsl::model {

namespace {

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool quantizable(const torch::Tensor& tensor) {
  return tensor.is_floating_point() && tensor.dim() >= 2 && tensor.numel() >= kMinQuantizedElements;
}

// Symmetric per-output-channel int8: returns {int8 values, float32 scales [dim 0]}.
std::pair<torch::Tensor, torch::Tensor> quantize(const torch::Tensor& weight) {
  const torch::Tensor rows = weight.detach().to(torch::kFloat32).reshape({weight.size(0), -1});
  torch::Tensor scale = std::get<0>(rows.abs().max(1)) / 127.0;
  scale = torch::where(scale > 0, scale, torch::ones_like(scale));
  const torch::Tensor q = (rows / scale.unsqueeze(1)).round().clamp(-127, 127).to(torch::kInt8);
  return {q.reshape(weight.sizes()).contiguous(), scale.contiguous()};
}

}  // namespace

WeightStorage parse_weight_storage(const std::string& name) {
  if (name == "f32") return WeightStorage::kFloat32;
  if (name == "f16") return WeightStorage::kFloat16;
  if (name == "int8") return WeightStorage::kInt8;
  throw std::invalid_argument("unknown weight storage '" + name + "' (known: f32, f16, int8)");
}

std::string weight_storage_name(WeightStorage storage) {
  switch (storage) {
    case WeightStorage::kFloat16:
      return "f16";
    case WeightStorage::kInt8:
      return "int8";
    case WeightStorage::kFloat32:
      break;
  }
  return "f32";
}

std::map<std::string, torch::Tensor> encode_weights(
    const std::map<std::string, torch::Tensor>& state, WeightStorage storage) {
  std::map<std::string, torch::Tensor> file;
  for (const auto& [key, tensor] : state) {
    const torch::Tensor t = tensor.detach().cpu();
    if (!t.is_floating_point()) {
      file[key] = t;
    } else if (storage == WeightStorage::kFloat16) {
      file[key] = t.to(torch::kFloat16);
    } else if (storage == WeightStorage::kInt8 && quantizable(t)) {
      auto [values, scale] = quantize(t);
      file[key] = values;
      file[key + kScaleSuffix] = scale;
    } else {
      file[key] = t.to(torch::kFloat32);
    }
  }
  return file;
}

std::map<std::string, torch::Tensor> decode_weights(
    const std::map<std::string, torch::Tensor>& file, const std::string& source_name) {
  const std::string suffix = kScaleSuffix;
  const auto fail = [&](const std::string& rule) {
    throw std::runtime_error("weights '" + source_name + "': " + rule);
  };
  std::map<std::string, torch::Tensor> state;
  for (const auto& [key, tensor] : file) {
    if (ends_with(key, suffix)) {
      const std::string base = key.substr(0, key.size() - suffix.size());
      if (!file.count(base)) fail("'" + key + "' has no tensor '" + base + "' to scale");
      continue;
    }
    const auto scale_it = file.find(key + suffix);
    if (scale_it == file.end()) {
      state[key] = tensor;
      continue;
    }
    const torch::Tensor& scale = scale_it->second;
    if (tensor.scalar_type() != torch::kInt8) fail("'" + key + "' has a scale but is not I8");
    if (scale.scalar_type() != torch::kFloat32 || scale.dim() != 1 || tensor.dim() < 1 ||
        scale.size(0) != tensor.size(0)) {
      fail("'" + key + suffix + "' must be F32 with one value per index of dimension 0 of '" + key +
           "'");
    }
    std::vector<int64_t> view(static_cast<std::size_t>(tensor.dim()), 1);
    view[0] = scale.size(0);
    state[key] = tensor.to(torch::kFloat32) * scale.reshape(view);
  }
  return state;
}

namespace {

// Writes float32 `state` to `out` under `storage`, with `file`'s metadata, "weight_storage" and
// `set_metadata`.
void write_weight_file(SafetensorsFile& file, const std::map<std::string, torch::Tensor>& state,
                       WeightStorage storage, const std::string& out,
                       const std::map<std::string, std::string>& set_metadata) {
  const auto encoded = encode_weights(state, storage);
  file.metadata["weight_storage"] = weight_storage_name(storage);
  for (const auto& [key, value] : set_metadata) file.metadata[key] = value;
  write_safetensors(out, {encoded.begin(), encoded.end()}, file.metadata);
}

}  // namespace

void convert_weight_file(const std::string& in, const std::string& out, WeightStorage storage,
                         const std::map<std::string, std::string>& set_metadata) {
  SafetensorsFile file = read_safetensors(in);
  write_weight_file(file, decode_weights(file.tensors, in), storage, out, set_metadata);
}

std::map<std::string, torch::Tensor> blend_weights(const std::map<std::string, torch::Tensor>& a,
                                                   const std::map<std::string, torch::Tensor>& b,
                                                   double weight, const std::string& b_name) {
  if (!(weight >= 0.0 && weight <= 1.0)) {
    throw std::invalid_argument("blend weight must be in [0, 1], got " + std::to_string(weight));
  }
  const auto fail = [&](const std::string& rule) {
    throw std::runtime_error("weights '" + b_name + "': " + rule);
  };
  if (a.size() != b.size()) {
    fail("holds " + std::to_string(b.size()) + " tensors, the weights it is blended with " +
         std::to_string(a.size()) + " (not the same architecture)");
  }
  std::map<std::string, torch::Tensor> blended;
  for (const auto& [key, x] : a) {
    const auto it = b.find(key);
    if (it == b.end()) fail("has no tensor '" + key + "' (not the same architecture)");
    const torch::Tensor& y = it->second;
    if (!x.sizes().equals(y.sizes()))
      fail("'" + key + "' has another shape (not the same architecture)");
    blended[key] = x.is_floating_point()
                       ? torch::lerp(x.to(torch::kFloat32), y.to(torch::kFloat32), weight)
                       : x;
  }
  return blended;
}

void blend_weight_files(const std::string& in, const std::string& other, double weight,
                        const std::string& out, WeightStorage storage,
                        const std::map<std::string, std::string>& set_metadata) {
  SafetensorsFile file = read_safetensors(in);
  const SafetensorsFile partner = read_safetensors(other);
  const auto blended = blend_weights(decode_weights(file.tensors, in),
                                     decode_weights(partner.tensors, other), weight, other);
  file.metadata["blended_with"] = std::filesystem::path(other).filename().string();
  std::ostringstream weight_text;
  weight_text << std::setprecision(15) << weight;  // 0.1 as "0.1", 1e-7 as "1e-07"
  file.metadata["blend_weight"] = weight_text.str();
  write_weight_file(file, blended, storage, out, set_metadata);
}

}  // namespace tistsl::model
