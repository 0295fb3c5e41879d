#include "model/conv_transpose2d.h"

#include <ATen/record_function.h>

#include <string>

#include "model/conv2d.h"

namespace tistsl::model {

namespace F = torch::nn::functional;

// Output row 2m + a reads padded input rows m, m+1, m+2 (input rows m-1, m, m+1) with kernel
// taps 3 + a - 2r for r = 0, 1, 2; a tap outside 0..3 is zero. With the kernel padded by one zero
// on each side, tap 3 + a - 2r sits at index 4 + a - 2r.
ConvWeights phased_weights(const torch::Tensor& weight, const torch::Tensor& bias,
                           torch::MemoryFormat format) {
  TORCH_CHECK(weight.dim() == 4 && weight.size(2) == 4 && weight.size(3) == 4,
              "conv_transpose2d_k4s2p1 needs a 4x4 kernel, got ", weight.sizes());
  const torch::Tensor padded = F::pad(weight, F::PadFuncOptions({1, 1, 1, 1}));  // [I,O,6,6]
  const auto options = torch::TensorOptions().dtype(torch::kLong).device(weight.device());
  const torch::Tensor taps[2] = {torch::tensor({4, 2, 0}, options),
                                 torch::tensor({5, 3, 1}, options)};  // phase 0, phase 1
  std::vector<torch::Tensor> phases;
  for (int64_t a = 0; a < 2; ++a) {
    const torch::Tensor rows = padded.index_select(2, taps[a]);
    for (int64_t b = 0; b < 2; ++b) phases.push_back(rows.index_select(3, taps[b]));  // [I,O,3,3]
  }
  // [4,I,O,3,3] -> [O,4,I,3,3] -> [4O,I,3,3]: output channel o * 4 + (a * 2 + b), the order
  // pixel_shuffle reads.
  const int64_t in = weight.size(0), out = weight.size(1);
  return ConvWeights{
      torch::stack(phases, 0).permute({2, 0, 1, 3, 4}).reshape({4 * out, in, 3, 3}).contiguous(
          format),
      bias.defined() ? bias.repeat_interleave(4) : torch::Tensor()};
}

torch::Tensor phased_forward(const torch::Tensor& input, const ConvWeights& phased) {
  RECORD_FUNCTION(kPhasedTransposeScope, std::vector<c10::IValue>({input}));
  return F::pixel_shuffle(conv2d(input, phased.weight, phased.bias, {1, 1}, {1, 1}, {1, 1}, 1), 2);
}

torch::Tensor conv_transpose2d_k4s2p1(const torch::Tensor& input, const torch::Tensor& weight,
                                      const torch::Tensor& bias) {
  return phased_forward(input, phased_weights(weight, bias, input.suggest_memory_format()));
}

bool runs_as_phases(const torch::nn::ConvTranspose2dImpl& layer, const torch::Tensor& input) {
  const auto& o = layer.options;
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&o.padding());
  const auto is = [](const torch::ExpandingArray<2>& array, int64_t value) {
    return array->at(0) == value && array->at(1) == value;
  };
  const bool k4s2p1 = padding != nullptr && is(*padding, 1) && is(o.kernel_size(), 4) &&
                      is(o.stride(), 2) && is(o.dilation(), 1) && is(o.output_padding(), 0) &&
                      o.groups() == 1;
  return k4s2p1 && input.is_cpu() && !torch::GradMode::is_enabled();
}

torch::Tensor cached_phased_forward(const torch::Tensor& input, const char* purpose,
                                    const std::vector<torch::Tensor>& sources,
                                    const std::function<ConvWeights()>& transposed) {
  const torch::MemoryFormat format = input.suggest_memory_format();
  const std::string keyed =
      std::string(purpose) + (format == torch::MemoryFormat::ChannelsLast ? ", channels last" : "");
  return phased_forward(input, derived_weights(keyed.c_str(), sources, [&] {
                          const ConvWeights direct = transposed();
                          return phased_weights(direct.weight, direct.bias, format);
                        }));
}

torch::Tensor transposed_forward(torch::nn::ConvTranspose2dImpl& layer,
                                 const torch::Tensor& input) {
  if (!runs_as_phases(layer, input)) return layer.forward(input);
  // The phased weight, derived once: rebuilding it per call took most of a small input's time
  // (1.8 ms of the feature decoder's [2,160,8,10] layer).
  return cached_phased_forward(input, "phases", {layer.weight, layer.bias}, [&] {
    return ConvWeights{layer.weight, layer.bias};
  });
}

}  // namespace tistsl::model
