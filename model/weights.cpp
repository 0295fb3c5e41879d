#include "model/weights.h"

#include <set>
#include <sstream>
#include <stdexcept>

#include "model/safetensors.h"

namespace tistsl::model {
namespace {

constexpr std::size_t kMaxListed = 12;
constexpr const char* kFusionPrefix = "fusion.";
constexpr const char* kBatchCounter = "num_batches_tracked";

bool is_fusion_key(const std::string& key) { return key.rfind(kFusionPrefix, 0) == 0; }

bool is_batch_counter(const std::string& key) {
  const auto dot = key.rfind('.');
  return key.compare(dot == std::string::npos ? 0 : dot + 1, std::string::npos, kBatchCounter) == 0;
}

// `key` with its first run of components `from` replaced by `to` ("" when `key` has none), so
// "cnet.layer2.0.norm3.weight" -> "cnet.layer2.0.downsample.1.weight" for ("norm3",
// "downsample.1").
std::string replace_components(const std::string& key, const std::string& from,
                               const std::string& to) {
  std::string dotted = "." + key;
  const auto pos = dotted.find("." + from + ".");
  if (pos == std::string::npos) return "";
  dotted.replace(pos + 1, from.size(), to);
  return dotted.substr(1);
}

std::string shape_string(torch::IntArrayRef shape) {
  std::ostringstream out;
  out << '[';
  for (std::size_t i = 0; i < shape.size(); ++i) out << (i ? "," : "") << shape[i];
  out << ']';
  return out.str();
}

void append_own_state(const std::string& prefix, const torch::nn::Module& module,
                      std::vector<std::pair<std::string, torch::Tensor>>* state) {
  for (const auto& item : module.named_parameters(/*recurse=*/false)) {
    state->emplace_back(prefix + item.key(), item.value());
  }
  for (const auto& item : module.named_buffers(/*recurse=*/false)) {
    if (!is_batch_counter(item.key())) state->emplace_back(prefix + item.key(), item.value());
  }
}

// What loading a file would do: the copies to make, or the problems that forbid it.
struct Plan {
  std::vector<std::pair<torch::Tensor, torch::Tensor>> copies;  // (model tensor, file tensor)
  std::vector<std::string> missing;
  std::vector<std::string> unexpected;
  std::vector<std::string> shape_mismatches;
  std::vector<std::string> dtype_mismatches;
  bool official_checkpoint = false;

  bool ok() const {
    return missing.empty() && unexpected.empty() && shape_mismatches.empty() &&
           dtype_mismatches.empty();
  }
};

// Records a problem of `file` against `target`, or returns false when there is none.
bool check_tensor(const std::string& key, const torch::Tensor& file, const torch::Tensor& target,
                  Plan* plan) {
  if (file.sizes() != target.sizes()) {
    plan->shape_mismatches.push_back(key + ": file " + shape_string(file.sizes()) + " model " +
                                     shape_string(target.sizes()));
    return true;
  }
  const bool convertible = target.is_floating_point() ? file.is_floating_point()
                                                      : file.scalar_type() == target.scalar_type();
  if (!convertible) {
    plan->dtype_mismatches.push_back(key + ": file " + c10::toString(file.scalar_type()) +
                                     " model " + c10::toString(target.scalar_type()));
    return true;
  }
  return false;
}

Plan make_plan(const torch::nn::Module& model, const std::map<std::string, torch::Tensor>& state) {
  const auto model_state = named_state(model);
  const std::map<std::string, torch::Tensor> targets(model_state.begin(), model_state.end());
  Plan plan;
  std::set<std::string> present;
  bool file_has_fusion = false;
  for (const auto& [key, tensor] : state) {
    file_has_fusion = file_has_fusion || is_fusion_key(key);
    if (is_batch_counter(key)) continue;
    const auto direct = targets.find(key);
    const auto alias = direct == targets.end()
                           ? targets.find(replace_components(key, "norm3", "downsample.1"))
                           : targets.end();
    if (direct == targets.end() && alias == targets.end()) {
      plan.unexpected.push_back(key);
      continue;
    }
    const bool is_alias = direct == targets.end();
    const torch::Tensor& target = is_alias ? alias->second : direct->second;
    const bool bad = check_tensor(key, tensor, target, &plan);
    if (is_alias) continue;
    present.insert(key);
    if (!bad) plan.copies.emplace_back(target, tensor);
  }
  bool model_has_fusion = false;
  for (const auto& [key, tensor] : model_state) {
    model_has_fusion = model_has_fusion || is_fusion_key(key);
    const bool fusion_exempt = !file_has_fusion && is_fusion_key(key);
    if (!present.count(key) && !fusion_exempt) plan.missing.push_back(key);
  }
  plan.official_checkpoint = model_has_fusion && !file_has_fusion;
  return plan;
}

// "2 missing keys (a, b)", listing at most kMaxListed entries; "" for an empty group.
std::string describe_group(const std::vector<std::string>& entries, const std::string& singular,
                           const std::string& plural) {
  if (entries.empty()) return "";
  std::string text =
      std::to_string(entries.size()) + " " + (entries.size() == 1 ? singular : plural) + " (";
  for (std::size_t i = 0; i < entries.size() && i < kMaxListed; ++i) {
    text += (i ? ", " : "") + entries[i];
  }
  if (entries.size() > kMaxListed) {
    text += ", ... and " + std::to_string(entries.size() - kMaxListed) + " more";
  }
  return text + ")";
}

std::string describe_problems(const Plan& plan, const std::string& source_name) {
  const std::string groups[] = {
      describe_group(plan.missing, "missing key", "missing keys"),
      describe_group(plan.unexpected, "unexpected key", "unexpected keys"),
      describe_group(plan.shape_mismatches, "shape mismatch", "shape mismatches"),
      describe_group(plan.dtype_mismatches, "dtype mismatch", "dtype mismatches"),
  };
  std::string text = "weights '" + source_name + "': ";
  bool first = true;
  for (const std::string& group : groups) {
    if (group.empty()) continue;
    text += (first ? "" : ", ") + group;
    first = false;
  }
  return text;
}

torch::Tensor for_file(const torch::Tensor& tensor) {
  const torch::Tensor t = tensor.detach();
  return t.is_floating_point() ? t.to(torch::kFloat32) : t;
}

}  // namespace

std::vector<std::pair<std::string, torch::Tensor>> named_state(const torch::nn::Module& model) {
  std::vector<std::pair<std::string, torch::Tensor>> state;
  append_own_state("", model, &state);
  for (const auto& item : model.named_modules("", /*include_self=*/false)) {
    append_own_state(item.key() + ".", *item.value(), &state);
  }
  return state;
}

LoadReport load_state(torch::nn::Module& model, const std::map<std::string, torch::Tensor>& state,
                      const std::string& source_name) {
  const Plan plan = make_plan(model, state);
  if (!plan.ok()) throw std::runtime_error(describe_problems(plan, source_name));
  {
    // copy_ into parameters that require grad is only allowed outside autograd.
    torch::NoGradGuard no_grad;
    for (const auto& [target, tensor] : plan.copies) target.copy_(tensor);
  }
  LoadReport report;
  report.official_checkpoint = plan.official_checkpoint;
  const std::string count = std::to_string(plan.copies.size()) + " tensors";
  report.summary = plan.official_checkpoint
                       ? "'" + source_name + "' is an official IGEV-Stereo checkpoint: loaded " +
                             count + ", temporal fusion left at its identity initialisation"
                       : "loaded " + count + " from '" + source_name + "'";
  return report;
}

LoadReport load_weights(torch::nn::Module& model, const std::string& path) {
  const SafetensorsFile file = read_safetensors(path);
  return load_state(model, decode_weights(file.tensors, path), path);
}

void save_weights(const torch::nn::Module& model, const std::string& path,
                  const std::map<std::string, std::string>& metadata, WeightStorage storage) {
  const auto state = named_state(model);
  std::set<std::string> keys;
  std::vector<std::pair<std::string, torch::Tensor>> tensors;
  for (const auto& [key, tensor] : state) {
    keys.insert(key);
    tensors.emplace_back(key, for_file(tensor));
  }
  // The official ResidualBlock's norm3 is its downsample.1: official code expects both keys.
  for (const auto& [key, tensor] : state) {
    const std::string alias = replace_components(key, "downsample.1", "norm3");
    if (!alias.empty() && !keys.count(alias)) tensors.emplace_back(alias, for_file(tensor));
  }
  if (storage == WeightStorage::kFloat32) return write_safetensors(path, tensors, metadata);
  const auto encoded = encode_weights({tensors.begin(), tensors.end()}, storage);
  std::map<std::string, std::string> tagged = metadata;
  tagged["weight_storage"] = weight_storage_name(storage);
  write_safetensors(path, {encoded.begin(), encoded.end()}, tagged);
}

}  // namespace tistsl::model
