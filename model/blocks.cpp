#include "model/blocks.h"

#include "model/conv2d.h"
#include "model/conv3d.h"
#include "model/conv_transpose2d.h"

namespace tistsl::model {

namespace nn = torch::nn;

torch::Tensor basic_leaky_relu_(torch::Tensor x) { return torch::leaky_relu_(x, 0.01); }

torch::Tensor instance_norm(const torch::Tensor& x) {
  return torch::instance_norm(x, /*weight=*/{}, /*bias=*/{}, /*running_mean=*/{},
                              /*running_var=*/{}, /*use_input_stats=*/true, /*momentum=*/0.1,
                              /*eps=*/1e-5, /*cudnn_enabled=*/false);
}

namespace {

// Whether bn(conv(x)) may run as one convolution with bn folded in: inference with the running
// statistics and the affine parameters.
template <typename BatchNorm>
bool folds(const BatchNorm& bn) {
  return !torch::GradMode::is_enabled() && !bn.is_training() && bn.options.track_running_stats() &&
         bn.options.affine();
}

// bn(y) = y * scale + shift per channel; a convolution bias b adds b * scale to the shift.
template <typename BatchNorm>
ConvWeights scale_and_shift(const BatchNorm& bn, const torch::Tensor& conv_bias) {
  const torch::Tensor scale = bn.weight * torch::rsqrt(bn.running_var + bn.options.eps());
  torch::Tensor shift = bn.bias - bn.running_mean * scale;
  if (conv_bias.defined()) shift = shift + conv_bias * scale;
  return ConvWeights{scale, shift};
}

// The sources a folded weight is derived from: it is derived again when one of them changes.
template <typename Conv, typename BatchNorm>
std::vector<torch::Tensor> fold_sources(const Conv& conv, const BatchNorm& bn) {
  return {conv.weight, conv.bias, bn.weight, bn.bias, bn.running_mean, bn.running_var};
}

torch::Tensor conv_batch_norm(nn::Conv2dImpl& conv, nn::BatchNorm2dImpl& bn, const torch::Tensor& x,
                              bool relu) {
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&conv.options.padding());
  const bool zero_padded = c10::get_if<torch::enumtype::kZeros>(&conv.options.padding_mode());
  if (!folds(bn) || padding == nullptr || !zero_padded) {
    torch::Tensor y = bn.forward(conv.forward(x));
    return relu ? y.relu_() : y;
  }
  const ConvWeights folded = derived_weights("batch norm folded", fold_sources(conv, bn), [&] {
    const ConvWeights affine = scale_and_shift(bn, conv.bias);
    return ConvWeights{(conv.weight * affine.weight.view({-1, 1, 1, 1}))
                           .contiguous(conv.weight.suggest_memory_format()),
                       affine.bias};
  });
  if (relu) {
    return conv2d_relu(x, folded.weight, folded.bias, conv.options.stride(), *padding,
                       conv.options.dilation(), conv.options.groups());
  }
  return conv2d(x, folded.weight, folded.bias, conv.options.stride(), *padding,
                conv.options.dilation(), conv.options.groups());
}

}  // namespace

torch::Tensor conv_batch_norm(nn::Conv2dImpl& conv, nn::BatchNorm2dImpl& bn,
                              const torch::Tensor& x) {
  return conv_batch_norm(conv, bn, x, /*relu=*/false);
}

torch::Tensor conv_batch_norm_relu(nn::Conv2dImpl& conv, nn::BatchNorm2dImpl& bn,
                                   const torch::Tensor& x) {
  return conv_batch_norm(conv, bn, x, /*relu=*/true);
}

torch::Tensor transposed_batch_norm(nn::ConvTranspose2dImpl& conv, nn::BatchNorm2dImpl& bn,
                                    const torch::Tensor& x) {
  if (!folds(bn) || !runs_as_phases(conv, x)) return bn.forward(transposed_forward(conv, x));
  return cached_phased_forward(x, "phases, batch norm folded", fold_sources(conv, bn), [&] {
    const ConvWeights affine = scale_and_shift(bn, conv.bias);
    // The transposed weight [I,O,4,4] holds output channels on axis 1.
    return ConvWeights{conv.weight * affine.weight.view({1, -1, 1, 1}), affine.bias};
  });
}

BasicConv2dImpl::BasicConv2dImpl(const ConvSpec& spec, Norm norm, bool relu) : relu_(relu) {
  if (spec.deconv) {
    conv_t = register_module(
        "conv", nn::ConvTranspose2d(nn::ConvTranspose2dOptions(spec.in, spec.out, spec.kernel)
                                        .stride(spec.stride)
                                        .padding(spec.padding)
                                        .bias(false)));
  } else {
    conv = register_module("conv", nn::Conv2d(nn::Conv2dOptions(spec.in, spec.out, spec.kernel)
                                                  .stride(spec.stride)
                                                  .padding(spec.padding)
                                                  .bias(false)));
  }
  if (norm == Norm::kBatch) bn = register_module("bn", nn::BatchNorm2d(spec.out));
}

torch::Tensor BasicConv2dImpl::forward(const torch::Tensor& x) {
  torch::Tensor y;
  if (bn) {
    y = conv ? conv_batch_norm(*conv, *bn, x) : transposed_batch_norm(*conv_t, *bn, x);
  } else {
    y = instance_norm(conv ? conv2d(*conv, x) : transposed_forward(*conv_t, x));
  }
  return relu_ ? basic_leaky_relu_(y) : y;
}

BasicConv3dImpl::BasicConv3dImpl(const ConvSpec& spec, bool use_bn, bool relu)
    : use_bn_(use_bn), relu_(relu), stride_(spec.stride), padding_(spec.padding) {
  if (spec.deconv) {
    TORCH_CHECK(spec.kernel == 4 && spec.stride == 2 && spec.padding == 1,
                "transposed 3D convolutions are implemented for kernel 4, stride 2, padding 1");
    conv_t = register_module(
        "conv", nn::ConvTranspose3d(nn::ConvTranspose3dOptions(spec.in, spec.out, spec.kernel)
                                        .stride(spec.stride)
                                        .padding(spec.padding)
                                        .bias(false)));
  } else {
    conv = register_module("conv", nn::Conv3d(nn::Conv3dOptions(spec.in, spec.out, spec.kernel)
                                                  .stride(spec.stride)
                                                  .padding(spec.padding)
                                                  .bias(false)));
  }
  bn = register_module("bn", nn::BatchNorm3d(spec.out));
}

torch::Tensor BasicConv3dImpl::forward(const torch::Tensor& x) {
  torch::Tensor y;
  if (use_bn_ && folds(*bn)) {
    // Inference: the normalisation folded into the convolution, as conv_batch_norm does in 2D.
    const ConvWeights folded = derived_weights(
        conv ? "3d batch norm folded" : "3d transposed batch norm folded",
        conv ? fold_sources(*conv, *bn) : fold_sources(*conv_t, *bn), [&] {
          const ConvWeights affine = scale_and_shift(*bn, {});
          // Output channels: axis 0 of a direct weight [O,I,k,k,k], axis 1 of a transposed one.
          const torch::Tensor scale =
              conv ? affine.weight.view({-1, 1, 1, 1, 1}) : affine.weight.view({1, -1, 1, 1, 1});
          return ConvWeights{((conv ? conv->weight : conv_t->weight) * scale).contiguous(),
                             affine.bias};
        });
    y = conv ? conv3d(x, folded.weight, folded.bias, stride_, padding_)
             : conv_transpose3d_k4s2p1(x, folded.weight, folded.bias);
  } else {
    y = conv ? conv3d(x, conv->weight, {}, stride_, padding_)
             : conv_transpose3d_k4s2p1(x, conv_t->weight);
    if (use_bn_) {
      y = cross_rank_sum && bn->is_training() ? synchronized_batch_norm3d(y, *bn, cross_rank_sum)
                                              : bn->forward(y);
    }
  }
  return relu_ ? basic_leaky_relu_(y) : y;
}

Conv2xImpl::Conv2xImpl(int64_t in, int64_t out, bool deconv, Norm norm) {
  const int64_t kernel = deconv ? 4 : 3;
  conv1 = register_module("conv1", BasicConv2d(ConvSpec{in, out, kernel, 2, 1, deconv}, norm));
  conv2 = register_module("conv2", BasicConv2d(ConvSpec{2 * out, 2 * out, 3, 1, 1}, norm));
}

torch::Tensor Conv2xImpl::forward(const torch::Tensor& x, const torch::Tensor& skip) {
  torch::Tensor y = conv1->forward(x);
  if (y.sizes() != skip.sizes()) {
    y = nn::functional::interpolate(y, nn::functional::InterpolateFuncOptions()
                                           .size(std::vector<int64_t>{skip.size(-2), skip.size(-1)})
                                           .mode(torch::kNearest));
  }
  return conv2->forward(torch::cat({y, skip}, 1));
}

FeatureAttImpl::FeatureAttImpl(int64_t volume_channels, int64_t feature_channels) {
  const int64_t mid = feature_channels / 2;
  feat_att = register_module(
      "feat_att",
      nn::Sequential(BasicConv2d(ConvSpec{feature_channels, mid, 1, 1, 0}, Norm::kBatch),
                     nn::Conv2d(nn::Conv2dOptions(mid, volume_channels, 1))));
}

torch::Tensor FeatureAttImpl::forward(const torch::Tensor& volume, const torch::Tensor& features) {
  const torch::Tensor gate = feat_att->forward(features).unsqueeze(2);  // [B,C,H,W] -> [B,C,1,H,W]
  return torch::sigmoid(gate) * volume;
}

ResidualBlockImpl::ResidualBlockImpl(int64_t in, int64_t planes, int64_t stride) {
  conv1 = register_module("conv1",
                          nn::Conv2d(nn::Conv2dOptions(in, planes, 3).padding(1).stride(stride)));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(planes, planes, 3).padding(1)));
  norm1 = register_module("norm1", nn::BatchNorm2d(planes));
  norm2 = register_module("norm2", nn::BatchNorm2d(planes));
  if (stride != 1 || in != planes) {
    downsample = register_module(
        "downsample", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, planes, 1).stride(stride)),
                                     nn::BatchNorm2d(planes)));
  }
}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = conv_batch_norm_relu(*conv1, *norm1, x);
  y = conv_batch_norm_relu(*conv2, *norm2, y);
  const torch::Tensor shortcut = downsample
                                     ? conv_batch_norm(*downsample[0]->as<nn::Conv2d>(),
                                                       *downsample[1]->as<nn::BatchNorm2d>(), x)
                                     : x;
  // With gradients out of place: the in-place ReLU above saved y for its backward. Without, in
  // place, one activation less at the encoder's peak (335 MB at 1024x1280 in float32); the same
  // sum where both are of one type.
  if (!torch::GradMode::is_enabled() && y.scalar_type() == shortcut.scalar_type()) {
    return y.add_(shortcut).relu_();
  }
  return (y + shortcut).relu_();
}

}  // namespace tistsl::model
