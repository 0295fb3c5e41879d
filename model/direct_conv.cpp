#include "model/direct_conv.h"

#include <ATen/record_function.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "model/conv2d.h"
#include "model/onednn_common.h"

namespace tistsl::model {

#if TISTSL_HAVE_ONEDNN

namespace {

using dnnl::memory;

memory::data_type onednn_type(torch::ScalarType type) {
  return type == torch::kBFloat16 ? memory::data_type::bf16 : memory::data_type::f32;
}

memory::dims dims_of(torch::IntArrayRef values) { return {values.begin(), values.end()}; }

// A tensor dense in `format` as a oneDNN memory descriptor: the convolution reads and writes the
// tensors where they are. The strides are the format's even where a size-1 dimension lets
// LibTorch keep others: a one-channel image with NCHW strides taken as channels-last sent oneDNN
// to its reference kernel.
memory::desc desc_of(const torch::Tensor& t, at::MemoryFormat format) {
  const int64_t c = t.size(1), h = t.size(2), w = t.size(3);
  const memory::dims strides = format == at::MemoryFormat::ChannelsLast
                                   ? memory::dims{h * w * c, 1, w * c, c}
                                   : memory::dims{c * h * w, h * w, w, 1};
  return memory::desc(dims_of(t.sizes()), onednn_type(t.scalar_type()), strides);
}

memory::desc desc_of(const torch::Tensor& vector) {
  return memory::desc({vector.size(0)}, onednn_type(vector.scalar_type()),
                      memory::format_tag::x);
}

// Everything the primitive depends on: the input's sizes and layout (channels-last or not), the
// weight's sizes, the types, whether there is a bias, and the geometry.
using Problem = std::tuple<std::vector<int64_t>, std::vector<int64_t>, std::vector<int64_t>,
                           int, int, std::vector<int64_t>, std::vector<int64_t>,
                           std::vector<int64_t>>;

struct Kernel {
  bool available = false;
  dnnl::convolution_forward::primitive_desc pd;
  dnnl::convolution_forward primitive;
};

const Kernel& kernel_for(const torch::Tensor& x, const torch::Tensor& weight,
                         const torch::Tensor& bias, const torch::Tensor& out,
                         at::MemoryFormat format, torch::IntArrayRef stride,
                         torch::IntArrayRef padding, torch::IntArrayRef dilation) {
  static std::mutex mutex;
  static std::map<Problem, std::unique_ptr<Kernel>> kernels;
  const Problem problem{x.sizes().vec(),
                        {format == at::MemoryFormat::ChannelsLast ? 1 : 0},
                        weight.sizes().vec(),
                        static_cast<int>(x.scalar_type()),
                        bias.defined() ? static_cast<int>(bias.scalar_type()) : -1,
                        stride.vec(),
                        padding.vec(),
                        dilation.vec()};
  const std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<Kernel>& slot = kernels[problem];
  if (slot) return *slot;
  slot = std::make_unique<Kernel>();
  const memory::desc weights(dims_of(weight.sizes()), onednn_type(weight.scalar_type()),
                             memory::format_tag::any);
  memory::dims dilates;  // oneDNN counts the gaps: 0 is a dense kernel
  for (const int64_t d : dilation) dilates.push_back(d - 1);
  const memory::dims pads = dims_of(padding);
  const auto desc =
      bias.defined()
          ? dnnl::convolution_forward::desc(
                dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
                desc_of(x, format), weights, desc_of(bias), desc_of(out, format), dims_of(stride),
                dilates, pads, pads)
          : dnnl::convolution_forward::desc(
                dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
                desc_of(x, format), weights, desc_of(out, format), dims_of(stride), dilates, pads,
                pads);
  dnnl::post_ops relu;
  relu.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
  dnnl::primitive_attr attr;
  attr.set_post_ops(relu);
  // A scratchpad per call (below): with oneDNN's own, one shared by every execution of the
  // primitive, two streams running the same layer at once (FVP and BVP in bidirectional mode)
  // wrote over each other's partial sums.
  attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  try {
    slot->pd = dnnl::convolution_forward::primitive_desc(desc, attr, onednn_cpu_engine());
    // The reference kernels run far below the unfused JIT convolution and ReLU.
    if (std::string(slot->pd.impl_info_str()).rfind("ref", 0) == 0) return *slot;
    slot->primitive = dnnl::convolution_forward(slot->pd);
    slot->available = true;
  } catch (const dnnl::error&) {
    slot->available = false;
  }
  return *slot;
}

// The weight reordered into the kernel's layout, once per weight and layout (derived_weights
// redoes it when the weight changes).
torch::Tensor blocked_weight(const Kernel& kernel, const torch::Tensor& weight) {
  const memory::desc layout = kernel.pd.weights_desc();
  // Kernels live as long as the program: their address names the layout.
  const std::string purpose =
      "oneDNN direct kernel " + std::to_string(reinterpret_cast<uintptr_t>(&kernel));
  return derived_weights(purpose.c_str(), {weight}, [&] {
           torch::Tensor blocked = torch::empty(
               {static_cast<int64_t>(layout.get_size())}, weight.options().dtype(torch::kUInt8));
           const torch::Tensor source = weight.contiguous();
           memory user(desc_of(source, at::MemoryFormat::Contiguous), onednn_cpu_engine(),
                       source.data_ptr());
           memory target(layout, onednn_cpu_engine(), blocked.data_ptr());
           dnnl::stream stream(onednn_cpu_engine());
           dnnl::reorder(user, target).execute(stream, user, target);
           stream.wait();
           return ConvWeights{blocked, {}};
         })
      .weight;
}

}  // namespace

torch::Tensor direct_conv2d_relu(const torch::Tensor& x, const torch::Tensor& weight,
                                 const torch::Tensor& bias, torch::IntArrayRef stride,
                                 torch::IntArrayRef padding, torch::IntArrayRef dilation) {
  const torch::ScalarType type = x.scalar_type();
  if (torch::GradMode::is_enabled() || !x.is_cpu() || !weight.is_cpu() || x.dim() != 4 ||
      weight.dim() != 4 || weight.size(1) != x.size(1) || weight.scalar_type() != type ||
      (type != torch::kFloat32 && type != torch::kBFloat16) ||
      !at::globalContext().userEnabledMkldnn() || stride.size() != 2 || padding.size() != 2 ||
      dilation.size() != 2 || (bias.defined() && (!bias.is_cpu() || bias.dim() != 1))) {
    return {};
  }
  const at::MemoryFormat format = convolution_output_format(x, weight);
  const torch::Tensor source = x.contiguous(format);
  std::vector<int64_t> out_sizes{x.size(0), weight.size(0)};
  for (int64_t i = 0; i < 2; ++i) {
    const int64_t span = dilation[i] * (weight.size(2 + i) - 1) + 1;
    out_sizes.push_back((x.size(2 + i) + 2 * padding[i] - span) / stride[i] + 1);
  }
  if (out_sizes[2] < 1 || out_sizes[3] < 1) return {};
  torch::Tensor out = torch::empty(out_sizes, x.options().memory_format(format));
  const torch::Tensor bias_plain = bias.defined() ? bias.contiguous() : bias;
  const Kernel& kernel =
      kernel_for(source, weight, bias_plain, out, format, stride, padding, dilation);
  if (!kernel.available) return {};
  RecordedConvolution record(kDirectReluScope, x, weight, bias, padding, stride, dilation);
  const torch::Tensor blocked = blocked_weight(kernel, weight);
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, memory(kernel.pd.src_desc(), onednn_cpu_engine(), source.data_ptr())},
      {DNNL_ARG_WEIGHTS, memory(kernel.pd.weights_desc(), onednn_cpu_engine(), blocked.data_ptr())},
      {DNNL_ARG_DST, memory(kernel.pd.dst_desc(), onednn_cpu_engine(), out.data_ptr())}};
  if (bias_plain.defined()) {
    args.emplace(DNNL_ARG_BIAS,
                 memory(kernel.pd.bias_desc(), onednn_cpu_engine(), bias_plain.data_ptr()));
  }
  const size_t scratchpad_bytes = kernel.pd.scratchpad_desc().get_size();
  torch::Tensor scratchpad;
  if (scratchpad_bytes > 0) {
    scratchpad = torch::empty({static_cast<int64_t>(scratchpad_bytes)},
                              x.options().dtype(torch::kUInt8));
    args.emplace(DNNL_ARG_SCRATCHPAD,
                 memory(kernel.pd.scratchpad_desc(), onednn_cpu_engine(), scratchpad.data_ptr()));
  }
  dnnl::stream stream(onednn_cpu_engine());
  kernel.primitive.execute(stream, args);
  stream.wait();
  record.set_output(out);
  return out;
}

#else

torch::Tensor direct_conv2d_relu(const torch::Tensor&, const torch::Tensor&, const torch::Tensor&,
                                 torch::IntArrayRef, torch::IntArrayRef, torch::IntArrayRef) {
  return {};
}

#endif

}  // namespace tistsl::model
