#include "stages/network/op_profiler.h"

#include <ATen/record_function.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

#include "model/conv2d.h"
#include "model/conv_transpose2d.h"
#include "model/fusion_kernels.h"

namespace tistsl::stages {

struct OpProfiler::State {
  std::mutex mutex;
  std::map<std::string, OpStat> stats;
  std::map<std::string, OpStat> convolutions;  // by shape
  std::map<std::string, OpStat> others;        // every other operator, by name and input shapes
  double flop = 0;
  bool other_shapes = false;  // whether `others` is kept (building its keys costs per operator)
};

namespace {

std::atomic<OpProfiler::State*> active{nullptr};
thread_local int convolution_depth = 0;
thread_local int phased_transpose_depth = 0;  // inside model::conv_transpose2d_k4s2p1

struct Started : at::ObserverContext {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  std::string shaped;  // shaped_key, taken at the start: the inputs may be gone at the end
};

double product(c10::IntArrayRef sizes, size_t from) {
  double p = 1;
  for (size_t i = from; i < sizes.size(); ++i) p *= static_cast<double>(sizes[i]);
  return p;
}

// aten::convolution(input, weight, bias, stride, padding, dilation, transposed, output_padding,
// groups) and aten::mkldnn_convolution(input, weight, bias, padding, stride, dilation, groups):
// 2 * (output elements of a direct conv | input elements of a transposed one) * (channels per
// group) * kernel volume. Weight is [out, in/g, k...] or [in, out/g, k...].
double convolution_flop(const at::RecordFunction& fn, const at::Tensor& output) {
  const auto inputs = fn.inputs();
  if (inputs.size() < 7 || !inputs[0].isTensor() || !inputs[1].isTensor()) return 0;
  const at::Tensor& input = inputs[0].toTensor();
  const at::Tensor& weight = inputs[1].toTensor();
  const bool transposed = inputs.size() >= 9 && inputs[6].isBool() && inputs[6].toBool();
  const double kernel = product(weight.sizes(), 2);
  if (transposed) {
    return 2.0 * static_cast<double>(input.numel()) * static_cast<double>(weight.size(1)) * kernel;
  }
  return 2.0 * static_cast<double>(output.numel()) * static_cast<double>(weight.size(1)) * kernel;
}

double bmm_flop(const at::RecordFunction& fn) {
  const auto inputs = fn.inputs();
  if (inputs.size() < 2 || !inputs[0].isTensor() || !inputs[1].isTensor()) return 0;
  const at::Tensor& a = inputs[0].toTensor();  // [b, m, k]
  const at::Tensor& b = inputs[1].toTensor();  // [b, k, n]
  if (a.dim() != 3 || b.dim() != 3) return 0;
  return 2.0 * static_cast<double>(a.size(0) * a.size(1) * a.size(2) * b.size(2));
}

std::string convolution_key(const at::RecordFunction& fn) {
  const auto inputs = fn.inputs();
  const char* kind = fn.name() == std::string(model::kWinogradScope) ? "wino " : "conv ";
  return c10::str(kind, inputs[0].toTensor().sizes(), " * ", inputs[1].toTensor().sizes());
}

// "aten::cat [1, 64, 64, 80] [1, 128, 64, 80]": the name and the sizes of the tensor inputs
// (those of a tensor list too), so that a copy or a concatenation can be traced to its layer.
std::string shaped_key(const at::RecordFunction& fn) {
  std::string key = fn.name();
  for (const c10::IValue& input : fn.inputs()) {
    if (input.isTensor()) {
      const at::Tensor& t = input.toTensor();
      if (t.defined()) key += c10::str(" ", t.sizes());
    } else if (input.isTensorList()) {
      for (const at::Tensor& t : input.toTensorVector()) {
        if (t.defined()) key += c10::str(" ", t.sizes());
      }
    }
  }
  return key;
}

// aten's convolutions, the Winograd one and the direct one with its ReLU fused (model/conv2d.h),
// and the fusion's paired 1x1 products (model/fusion_kernels.h), which record themselves with
// aten::mkldnn_convolution's inputs: the Winograd one counts the arithmetic of the direct
// convolution it replaces.
bool is_convolution(const std::string& name) {
  return name == "aten::convolution" || name == "aten::mkldnn_convolution" ||
         name == model::kWinogradScope || name == model::kDirectReluScope ||
         name == model::kPairedConv1x1Scope;
}

// The convolution entry points, which the convolution shapes already list.
bool is_convolution_call(const char* name) {
  return std::strncmp(name, "aten::conv", 10) == 0 || is_convolution(name) ||
         std::strcmp(name, "aten::_convolution") == 0;
}

bool is_phased_transpose(const char* name) {
  return std::strcmp(name, model::kPhasedTransposeScope) == 0;
}

std::unique_ptr<at::ObserverContext> on_start(const at::RecordFunction& fn) {
  if (is_convolution(fn.name())) ++convolution_depth;
  if (is_phased_transpose(fn.name())) ++phased_transpose_depth;
  auto started = std::make_unique<Started>();
  const OpProfiler::State* state = active.load();
  if (state != nullptr && state->other_shapes && convolution_depth == 0 &&
      !is_convolution_call(fn.name())) {
    started->shaped = shaped_key(fn);
  }
  return started;
}

void on_end(const at::RecordFunction& fn, at::ObserverContext* context) {
  OpProfiler::State* state = active.load();
  if (state == nullptr || context == nullptr) return;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                       static_cast<Started*>(context)->start)
                             .count();
  const std::string name = fn.name();
  if (is_phased_transpose(fn.name())) --phased_transpose_depth;
  double flop = 0;
  std::string shape;
  if (is_convolution(name)) {
    // Only the outermost convolution counts: aten::convolution calls mkldnn_convolution.
    const auto outputs = fn.outputs();
    if (--convolution_depth == 0 && !outputs.empty() && outputs[0].isTensor()) {
      // The transposed convolution's own arithmetic, not the zero taps of its phases.
      flop = convolution_flop(fn, outputs[0].toTensor()) *
             (phased_transpose_depth > 0 ? 4.0 / 9.0 : 1.0);
      if (flop > 0) shape = convolution_key(fn);
    }
  } else {
    if (name == "aten::bmm" && convolution_depth == 0) flop = bmm_flop(fn);
    shape = static_cast<Started*>(context)->shaped;
  }
  std::lock_guard<std::mutex> lock(state->mutex);
  OpStat& stat = state->stats[name];
  stat.name = name;
  stat.calls += 1;
  stat.seconds += seconds;
  state->flop += flop;
  if (!shape.empty()) {
    OpStat& by_shape = (is_convolution(name) ? state->convolutions : state->others)[shape];
    by_shape.name = shape;
    by_shape.calls += 1;
    by_shape.seconds += seconds;
    by_shape.flop += flop;
  }
}

std::vector<OpStat> by_decreasing_time(const std::map<std::string, OpStat>& stats) {
  std::vector<OpStat> out;
  for (const auto& [name, stat] : stats) out.push_back(stat);
  std::sort(out.begin(), out.end(),
            [](const OpStat& a, const OpStat& b) { return a.seconds > b.seconds; });
  return out;
}

}  // namespace

OpProfiler::OpProfiler(bool count_flop, bool other_shapes) {
  auto* state = new State;
  state->other_shapes = count_flop && other_shapes;
  State* expected = nullptr;
  if (!active.compare_exchange_strong(expected, state)) {
    delete state;
    throw std::logic_error("only one OpProfiler may be active at a time");
  }
  handle_ = at::addGlobalCallback(at::RecordFunctionCallback(&on_start, &on_end)
                                      .needsInputs(count_flop)
                                      .needsOutputs(count_flop)
                                      .scopes({at::RecordScope::FUNCTION}));
}

OpProfiler::~OpProfiler() {
  at::removeCallback(handle_);
  delete active.exchange(nullptr);
}

std::vector<OpStat> OpProfiler::stats() const {
  State* state = active.load();
  std::lock_guard<std::mutex> lock(state->mutex);
  return by_decreasing_time(state->stats);
}

std::vector<OpStat> OpProfiler::convolution_stats() const {
  State* state = active.load();
  std::lock_guard<std::mutex> lock(state->mutex);
  return by_decreasing_time(state->convolutions);
}

std::vector<OpStat> OpProfiler::other_stats() const {
  State* state = active.load();
  std::lock_guard<std::mutex> lock(state->mutex);
  return by_decreasing_time(state->others);
}

double OpProfiler::flop() const {
  State* state = active.load();
  std::lock_guard<std::mutex> lock(state->mutex);
  return state->flop;
}

void OpProfiler::reset() {
  State* state = active.load();
  std::lock_guard<std::mutex> lock(state->mutex);
  state->stats.clear();
  state->convolutions.clear();
  state->others.clear();
  state->flop = 0;
}

}  // namespace tistsl::stages
