#include "stages/training/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/core/Generator.h>

#include <map>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

#include "model/weights.h"
#include "stages/network/network_loading.h"

namespace tistsl::stages {

namespace {

constexpr const char* kFormat = "tistsl-training-checkpoint";
constexpr const char* kExpAvg = "adamw.exp_avg.";
constexpr const char* kExpAvgSq = "adamw.exp_avg_sq.";
constexpr const char* kStep = "adamw.step.";

using Named = std::vector<std::pair<std::string, torch::Tensor>>;

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw std::runtime_error("checkpoint '" + path + "': " + rule);
}

std::string state_key(const torch::Tensor& parameter) {
  return c10::guts::to_string(parameter.unsafeGetTensorImpl());  // as torch::optim keys its state
}

void append_prefixed(Named& out, const std::string& prefix, const torch::nn::Module& module) {
  for (auto& [key, tensor] : model::named_state(module)) out.emplace_back(prefix + key, tensor);
}

void append_optimizer(Named& out, Trainer& trainer) {
  auto& state = trainer.optimizer().state();
  for (const auto& item : trainer.student()->named_parameters()) {
    const auto it = state.find(state_key(item.value()));
    if (it == state.end()) continue;  // never had a gradient (e.g. fusion in pretraining)
    const auto& adam = static_cast<const torch::optim::AdamWParamState&>(*it->second);
    out.emplace_back(kExpAvg + item.key(), adam.exp_avg());
    out.emplace_back(kExpAvgSq + item.key(), adam.exp_avg_sq());
    out.emplace_back(kStep + item.key(), torch::full({1}, adam.step(), torch::kInt64));
  }
}

torch::Tensor torch_rng_state() {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  return generator.get_state();
}

std::map<std::string, torch::Tensor> with_prefix(const model::SafetensorsFile& file,
                                                 const std::string& prefix) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& [key, tensor] : file.tensors) {
    if (key.rfind(prefix, 0) == 0) out.emplace(key.substr(prefix.size()), tensor);
  }
  return out;
}

const torch::Tensor& tensor_at(const LoadedCheckpoint& c, const std::string& key) {
  const auto it = c.file.tensors.find(key);
  if (it == c.file.tensors.end()) fail(c.path, "has no tensor '" + key + "'");
  return it->second;
}

void restore_optimizer(const LoadedCheckpoint& c, Trainer& trainer) {
  auto& state = trainer.optimizer().state();
  state.clear();
  const torch::Device device = trainer.options().device;
  for (const auto& item : trainer.student()->named_parameters()) {
    if (c.file.tensors.count(kStep + item.key()) == 0) continue;
    auto adam = std::make_unique<torch::optim::AdamWParamState>();
    adam->step(tensor_at(c, kStep + item.key()).item<int64_t>());
    const torch::Tensor& exp_avg = tensor_at(c, kExpAvg + item.key());
    const torch::Tensor& exp_avg_sq = tensor_at(c, kExpAvgSq + item.key());
    if (exp_avg.sizes() != item.value().sizes() || exp_avg_sq.sizes() != item.value().sizes()) {
      fail(c.path, "AdamW state of '" + item.key() + "' does not match the parameter's shape");
    }
    const torch::ScalarType dtype = item.value().scalar_type();  // float32, or float64 (--float64)
    adam->exp_avg(exp_avg.to(device, dtype).clone());
    adam->exp_avg_sq(exp_avg_sq.to(device, dtype).clone());
    state[state_key(item.value())] = std::move(adam);
  }
}

}  // namespace

void save_checkpoint(const std::string& path, Trainer& trainer, const CheckpointInfo& info) {
  Named tensors;
  append_prefixed(tensors, "student.", *trainer.student());
  if (trainer.has_teacher()) append_prefixed(tensors, "teacher.", *trainer.teacher());
  append_optimizer(tensors, trainer);
  tensors.emplace_back("rng.torch", torch_rng_state());
  std::map<std::string, std::string> metadata = architecture_metadata(trainer.student()->options());
  metadata.insert({{"format", kFormat},
                   {"version", "1"},
                   {"stage", stage_name(trainer.options().stage)},
                   {"step", std::to_string(trainer.step_count())},
                   {"identity", info.identity},
                   {"rng", info.rng_state}});
  model::write_safetensors(path, tensors, metadata);
}

LoadedCheckpoint read_checkpoint(const std::string& path) {
  LoadedCheckpoint c;
  c.path = path;
  c.file = model::read_safetensors(path);
  const auto field = [&](const std::string& key) {
    const auto it = c.file.metadata.find(key);
    if (it == c.file.metadata.end()) fail(path, "has no metadata '" + key + "'");
    return it->second;
  };
  if (field("format") != kFormat) fail(path, "is not a tistsl training checkpoint");
  if (field("version") != "1") fail(path, "has unsupported version '" + field("version") + "'");
  c.stage = field("stage");
  c.info.identity = field("identity");
  c.info.rng_state = field("rng");
  try {
    c.step = std::stoll(field("step"));
  } catch (const std::exception&) {
    fail(path, "step '" + field("step") + "' is not a number");
  }
  return c;
}

void restore_checkpoint(const LoadedCheckpoint& c, Trainer& trainer) {
  if (c.stage != stage_name(trainer.options().stage)) {
    fail(c.path, "was written by --stage " + c.stage + ", this run is --stage " +
                     stage_name(trainer.options().stage));
  }
  model::load_state(*trainer.student(), with_prefix(c.file, "student."), c.path + " (student)");
  if (trainer.has_teacher()) {
    model::load_state(*trainer.teacher(), with_prefix(c.file, "teacher."), c.path + " (teacher)");
  }
  restore_optimizer(c, trainer);
  try {
    trainer.schedule().set_step_count(c.step);
  } catch (const std::out_of_range& error) {
    fail(c.path, error.what());
  }
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(tensor_at(c, "rng.torch"));
}

void export_weights(const std::string& path, model::TisStereo& model,
                    const std::map<std::string, std::string>& extra) {
  std::map<std::string, std::string> metadata = extra;
  for (const auto& [key, value] : architecture_metadata(model->options())) metadata[key] = value;
  model::save_weights(*model, path, metadata);
}

}  // namespace tistsl::stages
