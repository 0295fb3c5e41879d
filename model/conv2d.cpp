#include "model/conv2d.h"

#include <ATen/autocast_mode.h>
#include <ATen/record_function.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "model/onednn_config.h"

#if TISTSL_HAVE_ONEDNN
#include <oneapi/dnnl/dnnl.hpp>
#endif

namespace tistsl::model {

namespace {

// Below ~0.1 GFLOP the two layout changes around the Winograd kernel eat its gain (128 -> 64
// channels at 16x20: 0.93x of the direct convolution; 384 -> 128 at 64x80: 2.5x).
constexpr double kMinFlop = 1e8;
// The most memory one Winograd convolution may add on top of the direct one: its scratchpad and
// the blocked copies of its input and output. At 256x320 the largest layer takes 51 MB; at
// 1024x1280 the 1/4-resolution GRU would take 520 MB, and the direct convolution runs instead.
constexpr size_t kMaxExtraBytes = size_t{64} << 20;

bool is_3x3_same(const torch::Tensor& weight, torch::IntArrayRef stride,
                 torch::IntArrayRef padding, torch::IntArrayRef dilation, int64_t groups) {
  const auto all_equal = [](torch::IntArrayRef values, int64_t value) {
    for (const int64_t v : values) {
      if (v != value) return false;
    }
    return !values.empty();
  };
  return weight.dim() == 4 && weight.size(2) == 3 && weight.size(3) == 3 && groups == 1 &&
         all_equal(stride, 1) && all_equal(padding, 1) && all_equal(dilation, 1);
}

bool may_apply(const torch::Tensor& x, const torch::Tensor& weight, torch::IntArrayRef stride,
               torch::IntArrayRef padding, torch::IntArrayRef dilation, int64_t groups) {
  if (!x.defined() || !x.is_cpu() || x.dim() != 4 || x.scalar_type() != torch::kFloat32 ||
      !weight.is_cpu() || weight.scalar_type() != torch::kFloat32 ||
      torch::GradMode::is_enabled() || at::autocast::is_cpu_enabled() ||
      !at::globalContext().userEnabledMkldnn() ||
      !is_3x3_same(weight, stride, padding, dilation, groups) || weight.size(1) != x.size(1)) {
    return false;
  }
  const double flop = 2.0 * 9.0 * static_cast<double>(x.size(0) * x.size(2) * x.size(3)) *
                      static_cast<double>(x.size(1) * weight.size(0));
  return flop >= kMinFlop;
}

// Whether each of `sources` is still the tensor recorded, unchanged (an undefined one stays so).
// The weak pointers keep a freed tensor's address from being reused by another tensor while an
// entry holds them.
struct Sources {
  std::vector<c10::weak_intrusive_ptr<c10::TensorImpl, c10::UndefinedTensorImpl>> owners;
  std::vector<uint32_t> versions;
  std::vector<const void*> data;

  explicit Sources(const std::vector<torch::Tensor>& tensors) {
    for (const torch::Tensor& t : tensors) {
      if (!t.defined()) {
        data.push_back(nullptr);
        continue;
      }
      owners.emplace_back(t.getIntrusivePtr());
      // Inference tensors keep no version counter. The only ones here are derived weights,
      // which derived_weights owns and nothing changes in place.
      versions.push_back(
          t.is_inference() ? 0 : t.unsafeGetTensorImpl()->version_counter().current_version());
      data.push_back(t.data_ptr());
    }
  }
  bool expired() const {
    for (const auto& owner : owners) {
      if (owner.expired()) return true;
    }
    return false;
  }
  bool same_as(const Sources& other) const {
    return !expired() && versions == other.versions && data == other.data;
  }
};

#if TISTSL_HAVE_ONEDNN

using dnnl::memory;

dnnl::engine& cpu_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

// One convolution problem: batch, input and output channels, height, width, bias or not.
using Problem = std::tuple<int64_t, int64_t, int64_t, int64_t, int64_t, bool>;

struct Kernel {
  bool available = false;  // false: oneDNN has no Winograd kernel for it on this CPU
  dnnl::convolution_forward::primitive_desc pd;
  dnnl::convolution_forward primitive;
};

Problem problem_of(const torch::Tensor& x, const torch::Tensor& weight, bool bias) {
  return {x.size(0), x.size(1), weight.size(0), x.size(2), x.size(3), bias};
}

// The Winograd primitive of a problem, created once (also when there is none, so that a CPU
// without the kernels asks oneDNN once per shape).
const Kernel& kernel_for(const Problem& problem) {
  static std::mutex mutex;
  static std::map<Problem, std::unique_ptr<Kernel>> kernels;
  const std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<Kernel>& slot = kernels[problem];
  if (slot) return *slot;
  slot = std::make_unique<Kernel>();
  const auto [n, c, k, h, w, bias] = problem;
  const memory::desc src({n, c, h, w}, memory::data_type::f32, memory::format_tag::any);
  const memory::desc weights({k, c, 3, 3}, memory::data_type::f32, memory::format_tag::any);
  const memory::desc bias_desc({k}, memory::data_type::f32, memory::format_tag::x);
  const memory::desc dst({n, k, h, w}, memory::data_type::f32, memory::format_tag::any);
  const memory::dims ones{1, 1};
  try {
    const auto desc =
        bias ? dnnl::convolution_forward::desc(dnnl::prop_kind::forward_inference,
                                               dnnl::algorithm::convolution_winograd, src, weights,
                                               bias_desc, dst, ones, ones, ones)
             : dnnl::convolution_forward::desc(dnnl::prop_kind::forward_inference,
                                               dnnl::algorithm::convolution_winograd, src, weights,
                                               dst, ones, ones, ones);
    // The scratchpad (the transformed tiles, tens of MB) is ours to give (Workspace below).
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    slot->pd = dnnl::convolution_forward::primitive_desc(desc, attr, cpu_engine());
    const size_t extra = slot->pd.scratchpad_desc().get_size() + slot->pd.src_desc().get_size() +
                         slot->pd.dst_desc().get_size();
    if (extra > kMaxExtraBytes) return *slot;
    slot->primitive = dnnl::convolution_forward(slot->pd);
    slot->available = true;
  } catch (const dnnl::error&) {
    slot->available = false;
  }
  return *slot;
}

memory::format_tag user_tag(bool channels_last) {
  return channels_last ? memory::format_tag::nhwc : memory::format_tag::nchw;
}

// The weight in the kernel's transformed layout.
memory transform_weight(const Kernel& kernel, const torch::Tensor& weight, dnnl::stream& stream) {
  const torch::Tensor plain = weight.contiguous();
  memory user({{plain.size(0), plain.size(1), 3, 3}, memory::data_type::f32,
               memory::format_tag::oihw},
              cpu_engine(), plain.data_ptr());
  memory transformed(kernel.pd.weights_desc(), cpu_engine());
  dnnl::reorder(user, transformed).execute(stream, user, transformed);
  stream.wait();
  return transformed;
}

// A weight's transformed form per problem, valid while the weight lives and is unchanged.
struct CachedWeight {
  Sources sources;
  memory transformed;
};

memory cached_weight(const Kernel& kernel, const Problem& problem, const torch::Tensor& weight,
                     dnnl::stream& stream) {
  static std::mutex mutex;
  static std::map<std::pair<const c10::TensorImpl*, Problem>, CachedWeight> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  const std::pair<const c10::TensorImpl*, Problem> key{weight.unsafeGetTensorImpl(), problem};
  Sources now({weight});
  auto found = cache.find(key);
  if (found != cache.end() && found->second.sources.same_as(now)) {
    return found->second.transformed;
  }
  for (auto it = cache.begin(); it != cache.end();) {
    it = it->second.sources.expired() ? cache.erase(it) : std::next(it);
  }
  CachedWeight entry{std::move(now), transform_weight(kernel, weight, stream)};
  return cache.insert_or_assign(key, std::move(entry)).first->second.transformed;
}

// Per-thread buffers for the blocked input and output and the scratchpad, grown to the largest
// convolution seen and kept: their sizes vary per layer (8-43 MB at 256x320), and taking them from
// the allocator per call made it unmap and map ~33 blocks per frame, each faulting its pages in.
// Held: at most 3 x kMaxExtraBytes per thread that runs the network.
class Workspace {
 public:
  void* get(int slot, size_t bytes) {
    torch::Tensor& buffer = buffers_[slot];
    if (!buffer.defined() || static_cast<size_t>(buffer.numel()) < bytes) {
      buffer = torch::Tensor();  // freed before its successor is allocated
      buffer = torch::empty({static_cast<int64_t>(bytes)}, torch::kUInt8);
    }
    return buffer.data_ptr();
  }

 private:
  torch::Tensor buffers_[3];
};

enum Slot { kSource, kDestination, kScratchpad };

// The convolution on the kernel: the input reordered into the kernel's blocked layout, the
// output reordered back into the input's layout (NHWC for a channels-last input or weight, as
// LibTorch's convolution returns).
torch::Tensor run(const Kernel& kernel, const torch::Tensor& input, const torch::Tensor& weight,
                  const memory& transformed, const torch::Tensor& bias, dnnl::stream& stream) {
  const bool channels_last = input.suggest_memory_format() == at::MemoryFormat::ChannelsLast ||
                             weight.suggest_memory_format() == at::MemoryFormat::ChannelsLast;
  const at::MemoryFormat format =
      channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous;
  const torch::Tensor x = input.contiguous(format);
  const int64_t n = x.size(0), c = x.size(1), h = x.size(2), w = x.size(3), k = weight.size(0);
  dnnl::engine& engine = cpu_engine();

  memory src_user({{n, c, h, w}, memory::data_type::f32, user_tag(channels_last)}, engine,
                  x.data_ptr());
  thread_local Workspace workspace;
  memory src(kernel.pd.src_desc(), engine,
             workspace.get(kSource, kernel.pd.src_desc().get_size()));
  dnnl::reorder(src_user, src).execute(stream, src_user, src);

  memory dst(kernel.pd.dst_desc(), engine,
             workspace.get(kDestination, kernel.pd.dst_desc().get_size()));
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, transformed}, {DNNL_ARG_DST, dst}};
  torch::Tensor bias_plain;
  if (bias.defined()) {
    bias_plain = bias.to(torch::kFloat32).contiguous();
    args.emplace(DNNL_ARG_BIAS, memory({{k}, memory::data_type::f32, memory::format_tag::x},
                                       engine, bias_plain.data_ptr()));
  }
  args.emplace(DNNL_ARG_SCRATCHPAD,
               memory(kernel.pd.scratchpad_desc(), engine,
                      workspace.get(kScratchpad, kernel.pd.scratchpad_desc().get_size())));
  kernel.primitive.execute(stream, args);

  torch::Tensor out = torch::empty({n, k, h, w}, x.options().memory_format(format));
  memory dst_user({{n, k, h, w}, memory::data_type::f32, user_tag(channels_last)}, engine,
                  out.data_ptr());
  dnnl::reorder(dst, dst_user).execute(stream, dst, dst_user);
  stream.wait();
  return out;
}

// The Winograd convolution, or an undefined tensor where oneDNN has no kernel for it.
torch::Tensor winograd(const torch::Tensor& x, const torch::Tensor& weight,
                       const torch::Tensor& bias) {
  const Problem problem = problem_of(x, weight, bias.defined());
  const Kernel& kernel = kernel_for(problem);
  if (!kernel.available) return {};
  const int64_t groups = 1;
  const std::vector<int64_t> ones{1, 1};
  // The guard keeps a view of the inputs: they live until it ends.
  std::vector<c10::IValue> inputs;
  at::RecordFunction guard(at::RecordScope::FUNCTION);
  if (guard.isActive()) {
    if (guard.needsInputs()) {
      inputs = {x, weight, bias, ones, ones, ones, groups};
      guard.before(kWinogradScope, &inputs);
    } else {
      guard.before(kWinogradScope);
    }
  }
  dnnl::stream stream(cpu_engine());
  const memory transformed = cached_weight(kernel, problem, weight, stream);
  torch::Tensor out = run(kernel, x, weight, transformed, bias, stream);
  if (guard.isActive() && guard.needsOutputs()) guard.setOutputs(std::vector<c10::IValue>{out});
  return out;
}

#else

torch::Tensor winograd(const torch::Tensor&, const torch::Tensor&, const torch::Tensor&) {
  return {};
}

#endif

torch::IntArrayRef padding_of(const torch::nn::Conv2dImpl& layer) {
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&layer.options.padding());
  const bool zero_padded = c10::get_if<torch::enumtype::kZeros>(&layer.options.padding_mode());
  if (padding == nullptr || !zero_padded) return {};
  return *padding;
}

}  // namespace

bool winograd_applies(const torch::Tensor& x, const torch::Tensor& weight,
                      torch::IntArrayRef stride, torch::IntArrayRef padding,
                      torch::IntArrayRef dilation, int64_t groups) {
  if (!may_apply(x, weight, stride, padding, dilation, groups)) return false;
#if TISTSL_HAVE_ONEDNN
  return kernel_for(problem_of(x, weight, true)).available;
#else
  return false;
#endif
}

torch::Tensor conv2d(torch::nn::Conv2dImpl& layer, const torch::Tensor& x) {
  const torch::IntArrayRef padding = padding_of(layer);
  if (!padding.empty() && may_apply(x, layer.weight, layer.options.stride(), padding,
                                    layer.options.dilation(), layer.options.groups())) {
    torch::Tensor out = winograd(x, layer.weight, layer.bias);
    if (out.defined()) return out;
  }
  return layer.forward(x);
}

torch::Tensor conv2d(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                     torch::IntArrayRef stride, torch::IntArrayRef padding,
                     torch::IntArrayRef dilation, int64_t groups) {
  if (may_apply(x, weight, stride, padding, dilation, groups)) {
    torch::Tensor out = winograd(x, weight, bias);
    if (out.defined()) return out;
  }
  return torch::conv2d(x, weight, bias, stride, padding, dilation, groups);
}

ConvWeights derived_weights(const char* purpose, const std::vector<torch::Tensor>& sources,
                            const std::function<ConvWeights()>& derive) {
  TORCH_CHECK(!sources.empty() && sources[0].defined(), "derived_weights needs a first source");
  struct Entry {
    Sources sources;
    ConvWeights weights;
  };
  static std::mutex mutex;
  static std::map<std::pair<const c10::TensorImpl*, std::string>, Entry> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  const std::pair<const c10::TensorImpl*, std::string> key{sources[0].unsafeGetTensorImpl(),
                                                           purpose};
  Sources now(sources);
  auto found = cache.find(key);
  if (found != cache.end() && found->second.sources.same_as(now)) return found->second.weights;
  for (auto it = cache.begin(); it != cache.end();) {
    it = it->second.sources.expired() ? cache.erase(it) : std::next(it);
  }
  const torch::NoGradGuard no_grad;
  Entry entry{std::move(now), derive()};
  return cache.insert_or_assign(key, std::move(entry)).first->second.weights;
}

}  // namespace tistsl::model
