// What the two files that call oneDNN directly (conv2d.cpp, direct_conv.cpp) share. Internal to
// model/: it includes oneDNN's header where the build has it (onednn_config.h).
#pragma once

#include <ATen/record_function.h>
#include <torch/torch.h>

#include <vector>

#include "model/onednn_config.h"

#if TISTSL_HAVE_ONEDNN
#include <oneapi/dnnl/dnnl.hpp>
#endif

namespace tistsl::model {

#if TISTSL_HAVE_ONEDNN
// The process's one oneDNN CPU engine.
inline dnnl::engine& onednn_cpu_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}
#endif

// LibTorch's output layout for a convolution: channels-last where the input or the weight
// suggests it, contiguous otherwise.
inline at::MemoryFormat convolution_output_format(const torch::Tensor& x,
                                                  const torch::Tensor& weight) {
  return x.suggest_memory_format() == at::MemoryFormat::ChannelsLast ||
                 weight.suggest_memory_format() == at::MemoryFormat::ChannelsLast
             ? at::MemoryFormat::ChannelsLast
             : at::MemoryFormat::Contiguous;
}

// A convolution of ours recorded under `name` (ATen's RecordFunction) with
// aten::mkldnn_convolution's inputs (input, weight, bias, padding, stride, dilation, groups = 1),
// so that the profiler counts its arithmetic (stages/network/op_profiler.cpp); set_output once
// the result exists. Recording ends when this ends.
class RecordedConvolution {
 public:
  RecordedConvolution(const char* name, const torch::Tensor& x, const torch::Tensor& weight,
                      const torch::Tensor& bias, torch::IntArrayRef padding,
                      torch::IntArrayRef stride, torch::IntArrayRef dilation)
      : guard_(at::RecordScope::FUNCTION) {
    if (!guard_.isActive()) return;
    if (!guard_.needsInputs()) {
      guard_.before(name);
      return;
    }
    inputs_ = {x, weight, bias, padding.vec(), stride.vec(), dilation.vec(), int64_t{1}};
    guard_.before(name, &inputs_);
  }
  RecordedConvolution(const RecordedConvolution&) = delete;
  RecordedConvolution& operator=(const RecordedConvolution&) = delete;

  void set_output(const torch::Tensor& out) {
    if (guard_.isActive() && guard_.needsOutputs()) {
      guard_.setOutputs(std::vector<c10::IValue>{out});
    }
  }

 private:
  std::vector<c10::IValue> inputs_;  // before guard_, which keeps a view of them until it ends
  at::RecordFunction guard_;
};

}  // namespace tistsl::model
