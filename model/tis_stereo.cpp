#include "model/tis_stereo.h"

#include <algorithm>
#include <utility>

#include "model/fusion_kernels.h"
#include "model/conv2d.h"
#include "model/conv3d.h"
#include "model/conv_transpose2d.h"
#include "model/precision.h"
#include "model/upsample.h"

namespace tistsl::model {

namespace nn = torch::nn;

namespace {

// Official stems and spx_4: BasicConv_IN, then conv (no bias) + instance norm + ReLU.
nn::Sequential instance_stem(int64_t in, int64_t out, int64_t stride) {
  return nn::Sequential(BasicConv2d(ConvSpec{in, out, 3, stride, 1}, Norm::kInstance),
                        nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1).bias(false)),
                        nn::InstanceNorm2d(nn::InstanceNorm2dOptions(out)), nn::ReLU());
}

nn::Sequential superpixel_head() {
  return nn::Sequential(
      nn::ConvTranspose2d(nn::ConvTranspose2dOptions(2 * 32, 9, 4).stride(2).padding(1)));
}

torch::Tensor normalise(const torch::Tensor& image, torch::MemoryFormat format) {
  return (2 * (image / 255.0) - 1.0).contiguous(format);
}

void check_pair(const torch::Tensor& left, const torch::Tensor& right) {
  TORCH_CHECK(left.dim() == 4 && left.size(1) == 3, "stereo input must be [N,3,H,W], got ",
              left.sizes());
  TORCH_CHECK(left.sizes() == right.sizes(),
              "left and right images differ in shape: ", left.sizes(), " vs ", right.sizes());
  TORCH_CHECK(left.size(2) % 32 == 0 && left.size(3) % 32 == 0,
              "image height and width must be multiples of 32 (pad the input), got ", left.size(2),
              "x", left.size(3));
}

}  // namespace

TisStereoImpl::TisStereoImpl(TisOptions options) : options_(std::move(options)) {
  options_.validate();
  const auto& dims = options_.hidden_dims;
  const int64_t levels = options_.n_gru_layers;
  cnet = register_module("cnet", ContextEncoder(dims));
  update_block =
      register_module("update_block", UpdateBlock(dims, levels, options_.geo_channels()));
  context_zqr_convs = register_module("context_zqr_convs", nn::ModuleList());
  for (int64_t i = 0; i < levels; ++i) {
    context_zqr_convs->push_back(nn::Conv2d(nn::Conv2dOptions(dims[i], dims[i] * 3, 3).padding(1)));
  }
  feature = register_module("feature", Feature());
  stem_2 = register_module("stem_2", instance_stem(3, 32, 2));
  stem_4 = register_module("stem_4", instance_stem(32, 48, 2));
  spx = register_module("spx", superpixel_head());
  spx_2 = register_module("spx_2", Conv2x(24, 32, true, Norm::kInstance));
  spx_4 = register_module("spx_4", instance_stem(96, 24, 1));
  spx_2_gru = register_module("spx_2_gru", Conv2x(32, 32, true, Norm::kBatch));
  spx_gru = register_module("spx_gru", superpixel_head());
  conv = register_module("conv", BasicConv2d(ConvSpec{96, 96, 3, 1, 1}, Norm::kInstance));
  desc = register_module("desc", nn::Conv2d(nn::Conv2dOptions(96, 96, 1)));
  corr_stem = register_module("corr_stem", BasicConv3d(ConvSpec{8, 8, 3, 1, 1}));
  corr_feature_att = register_module("corr_feature_att", FeatureAtt(8, 96));
  cost_agg = register_module("cost_agg", Hourglass(8));
  classifier =
      register_module("classifier", nn::Conv3d(nn::Conv3dOptions(8, 1, 3).padding(1).bias(false)));
  fusion = register_module("fusion", nn::ModuleList());
  // GRU level k (0 = 1/4) has hidden_dims[2 - k] channels.
  for (int64_t k = 0; k < levels; ++k) {
    fusion->push_back(TemporalFusion(dims[2 - k], options_.fusion_reduction));
  }
}

TisStereoImpl::PairFeatures TisStereoImpl::pair_features(const torch::Tensor& image1,
                                                         const torch::Tensor& image2) {
  PairFeatures pair;
  if (torch::GradMode::is_enabled() || is_training()) {
    pair.features_left = feature->forward(image1);
    std::vector<torch::Tensor> features_right = feature->forward(image2);
    pair.stem_2x = stem_2->forward(image1);
    pair.features_left[0] = torch::cat({pair.features_left[0], stem_4->forward(pair.stem_2x)}, 1);
    features_right[0] =
        torch::cat({features_right[0], stem_4->forward(stem_2->forward(image2))}, 1);
    pair.match_left = desc->forward(conv->forward(pair.features_left[0]));
    pair.match_right = desc->forward(conv->forward(features_right[0]));
    return pair;
  }
  // At inference both views pass the shared layers as one batch: each layer's weights
  // (BatchNorm folded in per call) are prepared once, and every convolution has twice the work.
  // The same per-sample arithmetic (BatchNorm2d in eval mode, InstanceNorm per sample); training
  // keeps the official two passes.
  const int64_t n = image1.size(0);
  const torch::Tensor images = torch::cat({image1, image2}, 0);
  std::vector<torch::Tensor> features = feature->forward(images);
  const torch::Tensor stem_2x = stem_2->forward(images);
  features[0] = torch::cat({features[0], stem_4->forward(stem_2x)}, 1);
  const torch::Tensor match = desc->forward(conv->forward(features[0]));
  pair.stem_2x = stem_2x.narrow(0, 0, n).clone();  // the right half is not kept for refinement
  for (const torch::Tensor& level : features) pair.features_left.push_back(level.narrow(0, 0, n));
  pair.match_left = match.narrow(0, 0, n);
  pair.match_right = match.narrow(0, n, n);
  return pair;
}

FrameEncoding TisStereoImpl::encode(const torch::Tensor& left, const torch::Tensor& right,
                                    Outputs outputs, Trace* trace) {
  check_pair(left, right);
  const torch::Tensor image1 = normalise(left, memory_format_);
  const torch::Tensor image2 = normalise(right, memory_format_);
  FrameEncoding encoding;
  const PairFeatures pair = pair_features(image1, image2);
  encoding.stem_2x = pair.stem_2x;
  const std::vector<torch::Tensor>& features_left = pair.features_left;
  torch::Tensor volume =
      build_gwc_volume(pair.match_left, pair.match_right, options_.disparity_bins(), /*groups=*/8);
  volume = corr_feature_att->forward(corr_stem->forward(volume), features_left[0]);
  const torch::Tensor gev = cost_agg->forward(volume, features_left);
  if (trace != nullptr) trace->attended_volume = volume;
  // Not held through the context encoder, the frame's peak (126 MB at 1024x1280 in float32).
  volume.reset();
  // [B,1,D,H,W] -> [B,D,H,W], softmax over disparity
  encoding.init_disp = disparity_regression(
      torch::softmax(torch::GradMode::is_enabled()
                         ? conv3d(gev, classifier->weight, {}, 1, 1).squeeze(1)
                         : one_output_conv3d_3x3x3(gev, classifier->weight),
                     1));
  if (outputs == Outputs::kTraining) {
    const torch::Tensor xspx = spx_2->forward(spx_4->forward(features_left[0]), encoding.stem_2x);
    encoding.spx_pred = torch::softmax(spx->forward(xspx), 1);
  }
  encode_context(image1, encoding, trace);
  encoding.geo = std::make_shared<const CombinedGeoEncodingVolume>(
      at_least_float32(pair.match_left), at_least_float32(pair.match_right), at_least_float32(gev),
      options_.corr_radius, options_.corr_levels);
  if (trace != nullptr) {
    trace->features_left = features_left;
    trace->match_left = pair.match_left;
    trace->geo_encoding_volume = gev;
    trace->init_disp = encoding.init_disp;
  }
  return encoding;
}

void TisStereoImpl::encode_context(const torch::Tensor& image, FrameEncoding& encoding,
                                   Trace* trace) {
  ContextFeatures raw = cnet->forward(image, options_.n_gru_layers);
  for (size_t i = 0; i < raw.hidden.size(); ++i) {
    // Under autocast the recurrent state is in the autocast type, as in the official code
    // (torch.tanh of a bf16 convolution output) and as the fusion returns it in FVP and BVP. An
    // fp32 IP state moved the bf16 drift from fp32 by under 1e-3 px (parity cases 0.044 / 0.049)
    // and cost 1.5-3% of a bf16 frame in conversions (docs/speed.md, third round).
    encoding.net.push_back(torch::tanh(raw.hidden[i]));
    const torch::Tensor zqr =
        conv2d(*context_zqr_convs[i]->as<nn::Conv2d>(), torch::relu(raw.context[i]));
    // [B,3C,H,W] -> cz [0:C], cr [C:2C], cq [2C:3C]
    const std::vector<torch::Tensor> parts = zqr.chunk(3, 1);
    encoding.context.push_back({parts[0], parts[1], parts[2]});
  }
  if (trace != nullptr) trace->context = std::move(raw);
}

void TisStereoImpl::fuse(std::vector<torch::Tensor>& net, const std::vector<torch::Tensor>& other,
                         const std::vector<torch::Tensor>& other_pooled,
                         std::vector<torch::Tensor>* pooled) {
  if (pooled != nullptr) pooled->assign(net.size(), torch::Tensor());
  for (size_t k = 0; k < net.size(); ++k) {
    const torch::Tensor kept = k < other_pooled.size() ? other_pooled[k] : torch::Tensor();
    net[k] = fusion[k]->as<TemporalFusion>()->forward(
        net[k], other[k], kept, pooled != nullptr ? &(*pooled)[k] : nullptr);
  }
}

namespace {

// The statistics a recorded state keeps for the next frame's fusion (TemporalState::pooled):
// only where that fusion will take them, at inference for one sample.
std::vector<torch::Tensor> statistics_to_keep(const std::vector<torch::Tensor>& net) {
  std::vector<torch::Tensor> pooled;
  if (torch::GradMode::is_enabled()) return pooled;
  for (const torch::Tensor& state : net) {
    if (state.size(0) != 1) return {};
    pooled.push_back(channel_statistics(state));
  }
  return pooled;
}

}  // namespace

FramePrediction TisStereoImpl::refine(const FrameEncoding& encoding, const TemporalState* previous,
                                      bool record_state, int64_t iters, Outputs outputs,
                                      Trace* trace) {
  if (previous == nullptr) {
    return refine_consuming(encoding, nullptr, record_state, iters, outputs, trace);
  }
  TemporalState shared = *previous;  // the caller's tensors, referenced, not copied
  return refine_consuming(encoding, &shared, record_state, iters, outputs, trace);
}

FramePrediction TisStereoImpl::refine_consuming(const FrameEncoding& encoding,
                                                TemporalState* previous, bool record_state,
                                                int64_t iters, Outputs outputs, Trace* trace) {
  TORCH_CHECK(iters >= 1, "iterations must be >= 1, got ", iters);
  TORCH_CHECK(previous == nullptr || static_cast<int64_t>(previous->hidden.size()) >= iters,
              "the neighbour frame ran ", previous ? previous->hidden.size() : 0,
              " iterations, this frame needs ", iters);
  FramePrediction result;
  std::vector<torch::Tensor> net = encoding.net;
  torch::Tensor disp = encoding.init_disp.contiguous(memory_format_);
  if (previous != nullptr && options_.warm_start > 0.0) {
    TORCH_CHECK(previous->disparity.sizes() == disp.sizes(), "the neighbour frame's disparity is ",
                previous->disparity.sizes(), ", this frame's ", disp.sizes());
    disp = (1.0 - options_.warm_start) * disp + options_.warm_start * previous->disparity;
  }
  for (int64_t itr = 0; itr < iters; ++itr) {
    // No gradient along the disparity chain; the lookups still carry gradients to the GEV.
    disp = disp.detach();
    std::vector<torch::Tensor> pooled;  // net's statistics, for the next frame
    if (previous != nullptr) {
      const std::vector<torch::Tensor> none;
      const bool kept = static_cast<int64_t>(previous->pooled.size()) > itr;
      fuse(net, previous->hidden[itr], kept ? previous->pooled[itr] : none,
           record_state ? &pooled : nullptr);
      previous->hidden[itr].clear();
      if (kept) previous->pooled[itr].clear();
    } else if (record_state) {
      pooled = statistics_to_keep(net);
    }
    if (record_state) {
      result.state.hidden.push_back(net);
      // One entry per iteration, empty where a level's statistics are missing: the next frame
      // then pools the whole iteration's states itself.
      const bool complete =
          pooled.size() == net.size() &&
          std::all_of(pooled.begin(), pooled.end(), [](const torch::Tensor& t) { return t.defined(); });
      result.state.pooled.push_back(complete ? std::move(pooled) : std::vector<torch::Tensor>{});
    }
    const torch::Tensor geo = encoding.geo->lookup(disp).contiguous(memory_format_);
    if (trace != nullptr && itr == 0) trace->geo_iter0 = geo;
    const bool upsampled = outputs == Outputs::kTraining || itr == iters - 1;
    const UpdateOutput update =
        update_block->forward(net, encoding.context, geo, disp, /*mask_features=*/upsampled);
    disp = disp + update.delta_disp;
    if (!upsampled) continue;
    result.prediction.iterations.push_back(
        upsample_disp(disp, update.mask_features, encoding.stem_2x));
  }
  if (previous != nullptr && options_.temporal_filter > 0.0) {
    for (torch::Tensor& output : result.prediction.iterations) {
      output = temporal_filter(output, previous->output);
    }
  }
  if (record_state) {
    result.state.disparity = disp.detach();
    result.state.output = result.prediction.final().detach();
  }
  if (outputs == Outputs::kTraining) {
    result.prediction.init_disparity =
        context_upsample(encoding.init_disp * 4.0, at_least_float32(encoding.spx_pred));
  }
  return result;
}

torch::Tensor TisStereoImpl::temporal_filter(const torch::Tensor& disparity,
                                             const torch::Tensor& neighbour) const {
  TORCH_CHECK(neighbour.defined(), "the temporal filter needs the neighbour frame's output");
  TORCH_CHECK(neighbour.sizes() == disparity.sizes(), "the neighbour frame's output is ",
              neighbour.sizes(), ", this frame's ", disparity.sizes());
  const torch::Tensor difference = neighbour.to(disparity.scalar_type()) - disparity;
  const torch::Tensor gate = options_.temporal_filter *
                             torch::exp(-0.5 * (difference / options_.temporal_filter_px).square());
  return disparity + gate * difference;
}

torch::Tensor TisStereoImpl::upsample_disp(const torch::Tensor& disp,
                                           const torch::Tensor& mask_features,
                                           const torch::Tensor& stem_2x) {
  const torch::Tensor xspx = spx_2_gru->forward(mask_features, stem_2x);
  auto& head = *spx_gru[0]->as<nn::ConvTranspose2d>();
  const torch::Tensor weights = torch::softmax(transposed_forward(head, xspx), 1);
  return context_upsample(disp * 4.0, weights);
}

Prediction TisStereoImpl::forward(const torch::Tensor& left, const torch::Tensor& right,
                                  int64_t iters, Outputs outputs) {
  const FrameEncoding encoding = encode(left, right, outputs);
  return refine(encoding, nullptr, /*record_state=*/false, iters, outputs).prediction;
}

FramePrediction TisStereoImpl::forward_frame(const torch::Tensor& left, const torch::Tensor& right,
                                             const TemporalState* previous, int64_t iters,
                                             Outputs outputs) {
  const FrameEncoding encoding = encode(left, right, outputs);
  return refine(encoding, previous, /*record_state=*/true, iters, outputs);
}

FramePrediction TisStereoImpl::forward_frame(const torch::Tensor& left, const torch::Tensor& right,
                                             TemporalState&& previous, int64_t iters,
                                             Outputs outputs) {
  const FrameEncoding encoding = encode(left, right, outputs);
  return refine_consuming(encoding, previous.empty() ? nullptr : &previous, /*record_state=*/true,
                          iters, outputs, /*trace=*/nullptr);
}

std::vector<Prediction> TisStereoImpl::forward_clip(const torch::Tensor& left,
                                                    const torch::Tensor& right, Mode mode,
                                                    int64_t iters, Outputs outputs) {
  TORCH_CHECK(left.dim() == 5 && left.sizes() == right.sizes(),
              "a clip must be [T,N,3,H,W] for both views, got ", left.sizes(), " and ",
              right.sizes());
  const int64_t frames = left.size(0);
  std::vector<Prediction> predictions(static_cast<size_t>(frames));
  if (mode == Mode::kImage) {
    for (int64_t t = 0; t < frames; ++t)
      predictions[t] = forward(left[t], right[t], iters, outputs);
    return predictions;
  }
  // BVP walks the clip backwards; each frame fuses the state of the one visited before it.
  TemporalState neighbour;
  for (int64_t step = 0; step < frames; ++step) {
    const int64_t t = mode == Mode::kForward ? step : frames - 1 - step;
    FramePrediction frame = forward_frame(left[t], right[t], std::move(neighbour), iters, outputs);
    predictions[t] = std::move(frame.prediction);
    neighbour = std::move(frame.state);
  }
  return predictions;
}

void TisStereoImpl::set_temporal_filter(double weight, double sigma_px) {
  TisOptions changed = options_;
  changed.temporal_filter = weight;
  changed.temporal_filter_px = sigma_px;
  changed.validate();
  options_ = std::move(changed);
}

void TisStereoImpl::set_channels_last(bool on) {
  memory_format_ = on ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
  torch::NoGradGuard no_grad;
  for (auto& parameter : parameters()) {
    if (parameter.dim() == 4) parameter.set_data(parameter.contiguous(memory_format_));
  }
}

void TisStereoImpl::freeze_batchnorm2d() {
  for (auto& module : modules(/*include_self=*/false)) {
    if (auto* bn = module->as<nn::BatchNorm2d>()) bn->eval();
  }
}

void TisStereoImpl::hold_batchnorm3d_statistics() {
  for (auto& module : modules(/*include_self=*/false)) {
    if (auto* bn = module->as<nn::BatchNorm3d>()) bn->options.momentum(0.0);
  }
}

void TisStereoImpl::reset_fusion_to_identity() {
  for (auto& module : *fusion) module->as<TemporalFusion>()->reset_to_identity();
}

namespace {

int64_t count_parameters(const nn::Module& module, bool fusion_only) {
  int64_t total = 0;
  for (const auto& item : module.named_parameters()) {
    const bool is_fusion = item.key().rfind("fusion.", 0) == 0;
    if (is_fusion == fusion_only) total += item.value().numel();
  }
  return total;
}

}  // namespace

int64_t TisStereoImpl::igev_parameter_count() const { return count_parameters(*this, false); }

int64_t TisStereoImpl::fusion_parameter_count() const { return count_parameters(*this, true); }

}  // namespace tistsl::model
