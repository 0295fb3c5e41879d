#include "model/conv2d.h"

#include <ATen/autocast_mode.h>
#include <ATen/record_function.h>

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "model/direct_conv.h"
#include "model/onednn_common.h"

namespace tistsl::model {

namespace {

// Below ~0.1 GFLOP the two layout changes around the Winograd kernel eat its gain (128 -> 64
// channels at 16x20: 0.93x of the direct convolution; 384 -> 128 at 64x80: 2.5x).
constexpr double kMinFlop = 1e8;
// The most memory one Winograd convolution may add on top of the direct one: its scratchpad and
// the blocked copies of its input and output. Larger images run in bands of rows (bands_for);
// the 1/4-resolution GRU needs 47 MB at 256x320 and 520 MB at 1024x1280. With 16 MiB many
// layers fit in no band (the scratchpad does not shrink with the band) and a 1024x1280 frame
// took 15.8 s instead of 9.6; 32 MiB adds ~32 MB to the peak.
constexpr size_t kMaxExtraBytes = size_t{32} << 20;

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

thread_local bool winograd_enabled = true;  // NoWinogradGuard

bool may_apply(const torch::Tensor& x, const torch::Tensor& weight, torch::IntArrayRef stride,
               torch::IntArrayRef padding, torch::IntArrayRef dilation, int64_t groups) {
  if (!winograd_enabled || !x.defined() || !x.is_cpu() || x.dim() != 4 ||
      x.scalar_type() != torch::kFloat32 || !weight.is_cpu() ||
      weight.scalar_type() != torch::kFloat32 ||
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

// Drops the entries of a cache whose source tensors are gone (their weak pointers expired).
template <typename Cache>
void erase_expired(Cache& cache) {
  for (auto it = cache.begin(); it != cache.end();) {
    it = it->second.sources.expired() ? cache.erase(it) : std::next(it);
  }
}

#if TISTSL_HAVE_ONEDNN

using dnnl::memory;

// One convolution problem: batch, input and output channels, input rows, width, bias or not, the
// zero rows padded above and below (1 and 1 for a whole image, 0 at a band's inner edge), and
// whether a ReLU is fused into the output.
using Problem =
    std::tuple<int64_t, int64_t, int64_t, int64_t, int64_t, bool, int64_t, int64_t, bool>;

struct Kernel {
  bool available = false;  // false: oneDNN has no Winograd kernel for it on this CPU
  size_t extra_bytes = 0;  // scratchpad + blocked input + blocked output
  dnnl::convolution_forward::primitive_desc pd;
  dnnl::convolution_forward primitive;
};

Problem whole_image(const torch::Tensor& x, const torch::Tensor& weight, bool bias, bool relu) {
  return {x.size(0), x.size(1), weight.size(0), x.size(2), x.size(3), bias, 1, 1, relu};
}

// The Winograd primitive of a problem, created once (also when there is none, so that a CPU
// without the kernels asks oneDNN once per shape). `weight_layout`, where given and accepted,
// replaces the kernel's own choice: the bands of an image then share one transformed weight
// (their own choices differ for some layers, which kept two copies of the weight).
const Kernel& kernel_for(const Problem& problem, const memory::desc* weight_layout = nullptr) {
  static std::mutex mutex;
  static std::map<Problem, std::unique_ptr<Kernel>> kernels;
  const std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<Kernel>& slot = kernels[problem];
  if (slot) return *slot;
  slot = std::make_unique<Kernel>();
  const auto [n, c, k, h, w, bias, above, below, relu] = problem;
  const int64_t out_h = h + above + below - 2;
  const memory::desc src({n, c, h, w}, memory::data_type::f32, memory::format_tag::any);
  const memory::desc weights({k, c, 3, 3}, memory::data_type::f32, memory::format_tag::any);
  const memory::desc bias_desc({k}, memory::data_type::f32, memory::format_tag::x);
  const memory::desc dst({n, k, out_h, w}, memory::data_type::f32, memory::format_tag::any);
  const memory::dims ones{1, 1}, pad_begin{above, 1}, pad_end{below, 1};
  const auto primitive_desc = [&](const memory::desc& weights) {
    const auto desc =
        bias ? dnnl::convolution_forward::desc(dnnl::prop_kind::forward_inference,
                                               dnnl::algorithm::convolution_winograd, src, weights,
                                               bias_desc, dst, ones, pad_begin, pad_end)
             : dnnl::convolution_forward::desc(dnnl::prop_kind::forward_inference,
                                               dnnl::algorithm::convolution_winograd, src, weights,
                                               dst, ones, pad_begin, pad_end);
    // The scratchpad (the transformed tiles, tens of MB) is ours to give (Workspace below).
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    if (relu) {
      dnnl::post_ops post_ops;
      post_ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
      attr.set_post_ops(post_ops);
    }
    return dnnl::convolution_forward::primitive_desc(desc, attr, onednn_cpu_engine());
  };
  try {
    try {
      slot->pd = primitive_desc(weight_layout != nullptr ? *weight_layout : weights);
    } catch (const dnnl::error&) {
      if (weight_layout == nullptr) throw;
      slot->pd = primitive_desc(weights);
    }
    slot->extra_bytes = slot->pd.scratchpad_desc().get_size() + slot->pd.src_desc().get_size() +
                        slot->pd.dst_desc().get_size();
    if (slot->extra_bytes <= kMaxExtraBytes) {
      slot->primitive = dnnl::convolution_forward(slot->pd);
    }
    slot->available = true;
  } catch (const dnnl::error&) {
    slot->available = false;
  }
  return *slot;
}

// The weight in a kernel's transformed layout, reordered from HWIO: oneDNN's transform reads it
// faster than OIHW (13 against 21 ms for a 384 -> 128 weight on 2 threads).
memory transform_weight(const Kernel& kernel, const torch::Tensor& weight, dnnl::stream& stream) {
  const torch::Tensor hwio = weight.permute({2, 3, 1, 0}).contiguous();
  memory user({{weight.size(0), weight.size(1), 3, 3}, memory::data_type::f32,
               memory::format_tag::hwio},
              onednn_cpu_engine(), hwio.data_ptr());
  memory transformed(kernel.pd.weights_desc(), onednn_cpu_engine());
  dnnl::reorder(user, transformed).execute(stream, user, transformed);
  stream.wait();
  return transformed;
}

// A weight's transformed forms (one per layout the kernels ask for: bands of one image mostly
// share theirs), valid while the weight lives and is unchanged.
struct CachedWeight {
  Sources sources;
  std::vector<memory> transformed;
};

memory cached_weight(const Kernel& kernel, const torch::Tensor& weight, dnnl::stream& stream) {
  static std::mutex mutex;
  static std::map<const c10::TensorImpl*, CachedWeight> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  Sources now({weight});
  auto found = cache.find(weight.unsafeGetTensorImpl());
  if (found == cache.end() || !found->second.sources.same_as(now)) {
    erase_expired(cache);
    found = cache.insert_or_assign(weight.unsafeGetTensorImpl(), CachedWeight{std::move(now), {}})
                .first;
  }
  for (const memory& transformed : found->second.transformed) {
    if (transformed.get_desc() == kernel.pd.weights_desc()) return transformed;
  }
  found->second.transformed.push_back(transform_weight(kernel, weight, stream));
  return found->second.transformed.back();
}

// One buffer per call for the blocked input, the blocked output and the scratchpad, in a whole
// number of 8 MiB: exact sizes vary per layer, and the allocator's cache
// (pipeline/memory_policy.cpp) reuses a block only for requests up to 1.25x smaller, so buffers
// of exact sizes made it unmap and map ~33 blocks per 256x320 frame, each faulting its pages in.
// Returned after each call, the block serves the rest of the network too; three buffers kept
// per thread raised the peak at 1024x1280 by ~200 MB.
class Workspace {
 public:
  explicit Workspace(const dnnl::convolution_forward::primitive_desc& pd) {
    const size_t sizes[3] = {pd.src_desc().get_size(), pd.dst_desc().get_size(),
                             pd.scratchpad_desc().get_size()};
    constexpr size_t kAlign = 64, kStep = size_t{8} << 20;
    size_t total = 0;
    for (int i = 0; i < 3; ++i) {
      offsets_[i] = total;
      total += (sizes[i] + kAlign - 1) / kAlign * kAlign;
    }
    buffer_ = torch::empty({static_cast<int64_t>((total + kStep - 1) / kStep * kStep)},
                           torch::kUInt8);
  }
  void* source() { return at(0); }
  void* destination() { return at(1); }
  void* scratchpad() { return at(2); }

 private:
  void* at(int i) { return static_cast<uint8_t*>(buffer_.data_ptr()) + offsets_[i]; }
  torch::Tensor buffer_;
  size_t offsets_[3] = {0, 0, 0};
};

// Rows [row, row + rows) of a float32 [N,C,H,W] tensor in any strided layout, as oneDNN memory.
memory rows_of(const torch::Tensor& t, int64_t row, int64_t rows) {
  const memory::desc desc({t.size(0), t.size(1), rows, t.size(3)}, memory::data_type::f32,
                          memory::dims(t.strides().begin(), t.strides().end()));
  return memory(desc, onednn_cpu_engine(), t.data_ptr<float>() + row * t.stride(2));
}

// Output rows [out_row, out_row + out_rows) of the convolution on `kernel`, read from input rows
// [in_row, in_row + in_rows): the input band reordered into the kernel's blocked layout, the
// output band reordered back into `out`'s layout.
void run_band(const Kernel& kernel, const torch::Tensor& x, int64_t in_row, int64_t in_rows,
              const memory& transformed, const torch::Tensor& bias, torch::Tensor& out,
              int64_t out_row, int64_t out_rows, dnnl::stream& stream) {
  Workspace workspace(kernel.pd);
  memory src_user = rows_of(x, in_row, in_rows);
  memory src(kernel.pd.src_desc(), onednn_cpu_engine(), workspace.source());
  dnnl::reorder(src_user, src).execute(stream, src_user, src);
  memory dst(kernel.pd.dst_desc(), onednn_cpu_engine(), workspace.destination());
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, transformed}, {DNNL_ARG_DST, dst}};
  if (bias.defined()) {
    args.emplace(DNNL_ARG_BIAS,
                 memory({{bias.size(0)}, memory::data_type::f32, memory::format_tag::x},
                        onednn_cpu_engine(), bias.data_ptr()));
  }
  args.emplace(DNNL_ARG_SCRATCHPAD,
               memory(kernel.pd.scratchpad_desc(), onednn_cpu_engine(), workspace.scratchpad()));
  kernel.primitive.execute(stream, args);
  memory dst_user = rows_of(out, out_row, out_rows);
  dnnl::reorder(dst, dst_user).execute(stream, dst, dst_user);
  stream.wait();
}

// One band of output rows and the input rows it reads (one more on each inner side).
struct Band {
  int64_t out_row, out_rows, in_row, in_rows;
  const Kernel* kernel;
};

// The whole image as one band where its kernel fits kMaxExtraBytes, else bands of a multiple of
// 4 rows (the kernel's tile) that fit, each reading one halo row on its inner sides: a 1024x1280
// frame's 1/4-resolution GRU needs 520 MB whole and runs in 16 bands. Empty where a band's
// kernel is missing.
std::vector<Band> plan_bands(const Problem& image) {
  const auto [n, c, k, h, w, bias, above, below, relu] = image;
  const Kernel& whole = kernel_for(image);
  if (!whole.available) return {};
  if (whole.extra_bytes <= kMaxExtraBytes) return {{0, h, 0, h, &whole}};
  int64_t rows = static_cast<int64_t>(static_cast<double>(h) * kMaxExtraBytes /
                                      static_cast<double>(whole.extra_bytes)) /
                 4 * 4;
  for (rows = std::max<int64_t>(rows, 4);; rows -= 4) {
    std::vector<Band> bands;
    bool fits = true;
    for (int64_t row = 0; row < h && fits; row += rows) {
      const int64_t end = std::min(h, row + rows);
      const int64_t in_row = std::max<int64_t>(0, row - 1), in_end = std::min(h, end + 1);
      const memory::desc first_layout =
          bands.empty() ? memory::desc() : bands.front().kernel->pd.weights_desc();
      const Kernel& kernel =
          kernel_for({n, c, k, in_end - in_row, w, bias, row == 0 ? 1 : 0, end == h ? 1 : 0, relu},
                     bands.empty() ? nullptr : &first_layout);
      if (!kernel.available) return {};
      fits = kernel.extra_bytes <= kMaxExtraBytes;
      bands.push_back({row, end - row, in_row, in_end - in_row, &kernel});
    }
    if (fits) return bands;
    if (rows == 4) return {};
  }
}

// plan_bands, planned once per problem: the search tries band heights and asks for a kernel per
// band, work that every call of a layer would otherwise repeat.
const std::vector<Band>& bands_for(const torch::Tensor& x, const torch::Tensor& weight,
                                   bool bias, bool relu) {
  static std::mutex mutex;
  static std::map<Problem, std::vector<Band>> plans;
  const Problem image = whole_image(x, weight, bias, relu);
  const std::lock_guard<std::mutex> lock(mutex);
  auto found = plans.find(image);
  if (found == plans.end()) found = plans.emplace(image, plan_bands(image)).first;
  return found->second;
}

// The Winograd convolution (followed by a ReLU where `relu`), or an undefined tensor where oneDNN
// has no kernel for it.
torch::Tensor winograd(const torch::Tensor& input, const torch::Tensor& weight,
                       const torch::Tensor& bias, bool relu) {
  const std::vector<Band>& bands = bands_for(input, weight, bias.defined(), relu);
  if (bands.empty()) return {};
  const std::vector<int64_t> ones{1, 1};
  RecordedConvolution record(kWinogradScope, input, weight, bias, ones, ones, ones);
  // The output in LibTorch's layout (NHWC for a channels-last input or weight).
  const at::MemoryFormat format = convolution_output_format(input, weight);
  const torch::Tensor x = input.contiguous(format);
  const torch::Tensor bias_plain = bias.defined() ? bias.contiguous() : bias;
  torch::Tensor out = torch::empty({x.size(0), weight.size(0), x.size(2), x.size(3)},
                                   x.options().memory_format(format));
  dnnl::stream stream(onednn_cpu_engine());
  for (const Band& band : bands) {
    const memory transformed = cached_weight(*band.kernel, weight, stream);
    run_band(*band.kernel, x, band.in_row, band.in_rows, transformed, bias_plain, out,
             band.out_row, band.out_rows, stream);
  }
  record.set_output(out);
  return out;
}

#else

torch::Tensor winograd(const torch::Tensor&, const torch::Tensor&, const torch::Tensor&, bool) {
  return {};
}

#endif

torch::IntArrayRef padding_of(const torch::nn::Conv2dImpl& layer) {
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&layer.options.padding());
  const bool zero_padded = c10::get_if<torch::enumtype::kZeros>(&layer.options.padding_mode());
  if (padding == nullptr || !zero_padded) return {};
  return *padding;
}

// Under CPU autocast at inference, the weight and bias in the autocast type, converted once
// (derived_weights) instead of by autocast on every call: the same bits, without re-reading and
// re-writing every weight of every GRU iteration (~6 MB an iteration for the small preset, twice
// that for the official one). Undefined where autocast would not convert them.
ConvWeights in_autocast_type(const torch::Tensor& x, const torch::Tensor& weight,
                             const torch::Tensor& bias) {
  if (torch::GradMode::is_enabled() || !x.is_cpu() || !weight.is_cpu() ||
      !at::autocast::is_cpu_enabled()) {
    return {};
  }
  const torch::ScalarType type = at::autocast::get_autocast_cpu_dtype();
  if (type == torch::kFloat32 || weight.scalar_type() != torch::kFloat32 ||
      (bias.defined() && bias.scalar_type() != torch::kFloat32) ||
      (x.scalar_type() != torch::kFloat32 && x.scalar_type() != type)) {
    return {};
  }
  return derived_weights("autocast type", {weight, bias}, [&] {
    return ConvWeights{weight.to(type), bias.defined() ? bias.to(type) : bias};
  });
}

}  // namespace

NoWinogradGuard::NoWinogradGuard() : previous_(winograd_enabled) { winograd_enabled = false; }

NoWinogradGuard::~NoWinogradGuard() { winograd_enabled = previous_; }

bool winograd_applies(const torch::Tensor& x, const torch::Tensor& weight,
                      torch::IntArrayRef stride, torch::IntArrayRef padding,
                      torch::IntArrayRef dilation, int64_t groups) {
  if (!may_apply(x, weight, stride, padding, dilation, groups)) return false;
#if TISTSL_HAVE_ONEDNN
  return kernel_for(whole_image(x, weight, true, false)).available;
#else
  return false;
#endif
}

int64_t winograd_band_rows(const torch::Tensor& x, const torch::Tensor& weight) {
  const std::vector<int64_t> ones{1, 1};
  if (!may_apply(x, weight, ones, ones, ones, 1)) return 0;
#if TISTSL_HAVE_ONEDNN
  const std::vector<Band>& bands = bands_for(x, weight, /*bias=*/true, /*relu=*/false);
  return bands.empty() ? 0 : bands.front().out_rows;
#else
  return 0;
#endif
}

torch::Tensor conv2d(torch::nn::Conv2dImpl& layer, const torch::Tensor& x) {
  const torch::IntArrayRef padding = padding_of(layer);
  if (padding.empty()) return layer.forward(x);  // another padding mode: the layer's own
  return conv2d(x, layer.weight, layer.bias, layer.options.stride(), padding,
                layer.options.dilation(), layer.options.groups());
}

torch::Tensor conv2d(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                     torch::IntArrayRef stride, torch::IntArrayRef padding,
                     torch::IntArrayRef dilation, int64_t groups) {
  if (may_apply(x, weight, stride, padding, dilation, groups)) {
    torch::Tensor out = winograd(x, weight, bias, /*relu=*/false);
    if (out.defined()) return out;
  }
  const ConvWeights converted = in_autocast_type(x, weight, bias);
  if (converted.weight.defined()) {
    return torch::conv2d(x, converted.weight, converted.bias, stride, padding, dilation, groups);
  }
  return torch::conv2d(x, weight, bias, stride, padding, dilation, groups);
}

torch::Tensor conv2d_relu(torch::nn::Conv2dImpl& layer, const torch::Tensor& x) {
  const torch::IntArrayRef padding = padding_of(layer);
  if (padding.empty()) return layer.forward(x).relu_();
  return conv2d_relu(x, layer.weight, layer.bias, layer.options.stride(), padding,
                     layer.options.dilation(), layer.options.groups());
}

torch::Tensor conv2d_relu(const torch::Tensor& x, const torch::Tensor& weight,
                          const torch::Tensor& bias, torch::IntArrayRef stride,
                          torch::IntArrayRef padding, torch::IntArrayRef dilation,
                          int64_t groups) {
  // Under NoWinogradGuard too: the direct kernel's blocked weight is also derived per weight
  // change, and the EMA teacher's trainer tests took 3-5x as long with it.
  if (groups == 1 && !torch::GradMode::is_enabled() && winograd_enabled) {
    torch::Tensor out;
    if (may_apply(x, weight, stride, padding, dilation, groups)) {
      out = winograd(x, weight, bias, /*relu=*/true);
    }
    if (!out.defined()) {
      const ConvWeights converted = in_autocast_type(x, weight, bias);
      if (converted.weight.defined()) {
        // As autocast would: the input in the weight's (autocast) type.
        out = direct_conv2d_relu(x.to(converted.weight.scalar_type()), converted.weight,
                                 converted.bias, stride, padding, dilation);
      } else if (!at::autocast::is_cpu_enabled()) {
        out = direct_conv2d_relu(x, weight, bias, stride, padding, dilation);
      }
    }
    if (out.defined()) return out;
  }
  return conv2d(x, weight, bias, stride, padding, dilation, groups).relu_();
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
  erase_expired(cache);
  const torch::NoGradGuard no_grad;
  Entry entry{std::move(now), derive()};
  return cache.insert_or_assign(key, std::move(entry)).first->second.weights;
}

}  // namespace tistsl::model
