// TisStereo: IGEV-Stereo with temporal fusion of the GRU states, in three modes (paper Sec. III-A).
#pragma once

#include <torch/torch.h>

#include <memory>
#include <vector>

#include "model/blocks.h"
#include "model/context_encoder.h"
#include "model/cost_volume.h"
#include "model/feature.h"
#include "model/geometry.h"
#include "model/options.h"
#include "model/temporal_fusion.h"
#include "model/update.h"

namespace tistsl::model {

// IP: frames independent. FVP: each frame fuses the states of the previous one (causal).
// BVP: each frame fuses the states of the next one; BVP(clip) == reverse(FVP(reverse(clip))).
enum class Mode { kImage, kForward, kBackward };

// Training outputs: the upsampled initial disparity and one prediction per iteration.
// Inference outputs: only the last iteration, upsampled (the official test_mode).
enum class Outputs { kInference, kTraining };

// The hidden states that entered one frame's GRUs, after fusion, at every iteration:
// hidden[iteration][level], level 0 = 1/4. The next frame (FVP) fuses them at the same iteration.
// `disparity` is the frame's final disparity at 1/4 resolution, in 1/4 pixels, without gradient:
// the next frame's warm start (TisOptions::warm_start). `output` is its final full-resolution
// disparity after the temporal filter, without gradient: the next frame's filter reference.
// `pooled[iteration][level]` is hidden's channel_statistics at inference, taken while the state
// was in cache (TemporalFusion::forward); empty where gradients were on, and then pooled again.
struct TemporalState {
  std::vector<std::vector<torch::Tensor>> hidden;
  std::vector<std::vector<torch::Tensor>> pooled;
  torch::Tensor disparity;
  torch::Tensor output;
  bool empty() const { return hidden.empty(); }
};

// Full-resolution disparities [N,1,H,W] in pixels of the input.
struct Prediction {
  torch::Tensor init_disparity;           // training outputs only
  std::vector<torch::Tensor> iterations;  // training: one per iteration; inference: last only
  const torch::Tensor& final() const { return iterations.back(); }
};

struct FramePrediction {
  Prediction prediction;
  TemporalState state;  // empty unless requested
};

// What a frame computes once, before the iterations.
struct FrameEncoding {
  torch::Tensor stem_2x;    // [N,32,H/2,W/2], guidance of the convex upsampler
  torch::Tensor init_disp;  // [N,1,H/4,W/4], soft-argmin of the GEV, in 1/4 pixels
  torch::Tensor spx_pred;   // [N,9,H,W] upsampling weights of init_disp (training outputs only)
  std::vector<torch::Tensor> net;   // GRU hidden states, level 0 = 1/4
  std::vector<GruContext> context;  // cz, cr, cq per level
  std::shared_ptr<const CombinedGeoEncodingVolume> geo;
};

// Intermediate tensors for parity checks against the official code; filled when passed.
struct Trace {
  std::vector<torch::Tensor> features_left;  // {1/4 (with stem_4x, 96 ch), 1/8, 1/16, 1/32}
  torch::Tensor match_left;                  // descriptor at 1/4
  torch::Tensor attended_volume;             // GWC volume after corr_stem and feature attention
  torch::Tensor geo_encoding_volume;
  torch::Tensor init_disp;  // 1/4 pixels
  ContextFeatures context;  // raw cnet outputs
  torch::Tensor geo_iter0;  // the lookup of the first iteration
};

// Submodules carry the official attribute names, so official IGEV-Stereo weights load key for
// key; the temporal fusion modules live under `fusion.<level>`. Inputs are RGB in 0..255,
// [N,3,H,W] with H and W multiples of 32. Not thread-safe: one forward at a time per instance
// (BatchNorm3d in training mode updates its statistics).
class TisStereoImpl : public torch::nn::Module {
 public:
  explicit TisStereoImpl(TisOptions options = {});

  // Image prediction (IP) of one stereo pair.
  Prediction forward(const torch::Tensor& left, const torch::Tensor& right, int64_t iters = 12,
                     Outputs outputs = Outputs::kInference);
  // One frame of a stream: fuses `previous` (the neighbour frame's state; nullptr = none, as for
  // the first frame in FVP) and returns this frame's state for the next one.
  FramePrediction forward_frame(const torch::Tensor& left, const torch::Tensor& right,
                                const TemporalState* previous, int64_t iters = 12,
                                Outputs outputs = Outputs::kInference);
  // The same, consuming `previous` (empty = none): each iteration's neighbour states are freed
  // once fused, so a stream holds about one frame's states instead of two (12 iterations at 1/4,
  // 1/8 and 1/16: 660 MB at 1024x1280 for the official preset in float32).
  FramePrediction forward_frame(const torch::Tensor& left, const torch::Tensor& right,
                                TemporalState&& previous, int64_t iters = 12,
                                Outputs outputs = Outputs::kInference);
  // A clip [T,N,3,H,W] in any mode; predictions in time order.
  std::vector<Prediction> forward_clip(const torch::Tensor& left, const torch::Tensor& right,
                                       Mode mode, int64_t iters = 12,
                                       Outputs outputs = Outputs::kInference);

  // The two halves of a frame, exposed for tests and for stages that reuse an encoding.
  FrameEncoding encode(const torch::Tensor& left, const torch::Tensor& right, Outputs outputs,
                       Trace* trace = nullptr);
  FramePrediction refine(const FrameEncoding& encoding, const TemporalState* previous,
                         bool record_state, int64_t iters, Outputs outputs, Trace* trace = nullptr);

  // The official `freeze_bn`: BatchNorm2d modules to eval mode (BatchNorm3d keeps its mode).
  // Call after train(); train() alone does not do it.
  void freeze_batchnorm2d();
  // BatchNorm3d keeps normalising with the statistics of each batch in training mode, but its
  // running statistics (what inference normalises with) stay as they are: momentum 0. For
  // fine-tuning at small batches, where the running statistics would otherwise follow the last
  // few crops (data/weights/README.md, "Seventh pilot").
  void hold_batchnorm3d_statistics();
  // Runs the 2D layers in channels-last (NHWC) layout: every 4D weight is stored so, and the
  // images and per-iteration tensors enter so. oneDNN then convolves without reordering each
  // input and output. Same arithmetic, another summation order; any mode, training included.
  // Weights keep their values and are written to files alike. Figures: docs/speed.md.
  void set_channels_last(bool on);
  bool channels_last() const { return memory_format_ == torch::MemoryFormat::ChannelsLast; }
  // Restores every fusion module to its identity initialisation.
  void reset_fusion_to_identity();
  int64_t igev_parameter_count() const;    // 12,598,114 for the official options
  int64_t fusion_parameter_count() const;  // the temporal fusion modules
  const TisOptions& options() const { return options_; }
  // The temporal filter has no parameters, so a loaded network may run with another one. Throws
  // std::invalid_argument as TisOptions::validate() does.
  void set_temporal_filter(double weight, double sigma_px);

  ContextEncoder cnet{nullptr};
  UpdateBlock update_block{nullptr};
  torch::nn::ModuleList context_zqr_convs{nullptr};
  Feature feature{nullptr};
  torch::nn::Sequential stem_2{nullptr};
  torch::nn::Sequential stem_4{nullptr};
  torch::nn::Sequential spx{nullptr};
  Conv2x spx_2{nullptr};
  torch::nn::Sequential spx_4{nullptr};
  Conv2x spx_2_gru{nullptr};
  torch::nn::Sequential spx_gru{nullptr};
  BasicConv2d conv{nullptr};
  torch::nn::Conv2d desc{nullptr};
  BasicConv3d corr_stem{nullptr};
  FeatureAtt corr_feature_att{nullptr};
  Hourglass cost_agg{nullptr};
  torch::nn::Conv3d classifier{nullptr};
  torch::nn::ModuleList fusion{nullptr};  // TemporalFusion per GRU level, 0 = 1/4

 private:
  // What the two views' shared layers give: the left view's feature pyramid (1/4 level with the
  // stem's channels), the left 1/2 stem, and both views' matching descriptors.
  struct PairFeatures {
    std::vector<torch::Tensor> features_left;
    torch::Tensor stem_2x, match_left, match_right;
  };
  PairFeatures pair_features(const torch::Tensor& image1, const torch::Tensor& image2);
  torch::Tensor upsample_disp(const torch::Tensor& disp, const torch::Tensor& mask_features,
                              const torch::Tensor& stem_2x);
  void encode_context(const torch::Tensor& image, FrameEncoding& encoding, Trace* trace);
  // net[k] <- fusion[k](net[k], other[k]); other_pooled: other's statistics, or empty; pooled, where
  // given, receives net's after the fusion (empty where they are not kept).
  void fuse(std::vector<torch::Tensor>& net, const std::vector<torch::Tensor>& other,
            const std::vector<torch::Tensor>& other_pooled, std::vector<torch::Tensor>* pooled);
  // refine(), dropping each of `previous`'s hidden states (nullptr = none) once fused.
  FramePrediction refine_consuming(const FrameEncoding& encoding, TemporalState* previous,
                                   bool record_state, int64_t iters, Outputs outputs,
                                   Trace* trace);
  torch::Tensor temporal_filter(const torch::Tensor& disparity,
                                const torch::Tensor& neighbour) const;

  TisOptions options_;
  torch::MemoryFormat memory_format_ = torch::MemoryFormat::Contiguous;
};
TORCH_MODULE(TisStereo);

}  // namespace tistsl::model
