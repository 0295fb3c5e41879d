// Building blocks against hand-computed values, options validation and the parameter count.
#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>

#include <iostream>

#include "model/blocks.h"
#include "model/conv3d.h"
#include "model/conv_transpose2d.h"
#include "model/cost_volume.h"
#include "model/fusion_kernels.h"
#include "model/geometry.h"
#include "model/temporal_fusion.h"
#include "model/tis_stereo.h"
#include "model/update.h"
#include "model/upsample.h"

namespace tistsl::model {
namespace {

TEST(GwcVolume, MeansProductsWithinGroupsAndZeroesBeyondTheLeftEdge) {
  // Two channels, one group, a row of three pixels: left = {1,2,3} x {1,1,1}, right = {4,5,6} x
  // {2,2,2}.
  const torch::Tensor left = torch::tensor({1.f, 2.f, 3.f, 1.f, 1.f, 1.f}).view({1, 2, 1, 3});
  const torch::Tensor right = torch::tensor({4.f, 5.f, 6.f, 2.f, 2.f, 2.f}).view({1, 2, 1, 3});
  const torch::Tensor volume = build_gwc_volume(left, right, 2, 1);
  ASSERT_EQ(volume.sizes(), (std::vector<int64_t>{1, 1, 2, 1, 3}));
  // d = 0: ((1*4 + 1*2) / 2, (2*5 + 2) / 2, (3*6 + 2) / 2)
  EXPECT_TRUE(torch::allclose(volume[0][0][0][0], torch::tensor({3.f, 6.f, 10.f})));
  // d = 1: x = 0 has no match; x = 1: (2*4 + 2) / 2; x = 2: (3*5 + 2) / 2
  EXPECT_TRUE(torch::allclose(volume[0][0][1][0], torch::tensor({0.f, 5.f, 8.5f})));
}

TEST(DisparityRegression, ReturnsTheExpectedBin) {
  torch::Tensor probability = torch::zeros({1, 4, 1, 2});
  probability[0][3][0][0] = 1;
  probability[0][1][0][1] = 0.5;
  probability[0][2][0][1] = 0.5;
  EXPECT_TRUE(
      torch::allclose(disparity_regression(probability).flatten(), torch::tensor({3.f, 1.5f})));
}

TEST(ContextUpsample, ConvexWeightsOverAZeroPaddedNeighbourhood) {
  const torch::Tensor disp = torch::full({1, 1, 1, 1}, 9.0f);
  // Uniform weights: only the centre tap is inside the 1x1 image, the rest reads zero padding.
  const torch::Tensor uniform = torch::full({1, 9, 4, 4}, 1.0f / 9);
  EXPECT_TRUE(torch::allclose(context_upsample(disp, uniform), torch::ones({1, 1, 4, 4})));
  // A one-hot centre weight replicates each parent pixel (nearest x4).
  const torch::Tensor grid = torch::arange(4, torch::kFloat32).view({1, 1, 2, 2});
  torch::Tensor centre = torch::zeros({1, 9, 8, 8});
  centre.select(1, 4).fill_(1);
  const torch::Tensor up = context_upsample(grid, centre);
  EXPECT_EQ(up[0][0][0][3].item<float>(), 0.f);
  EXPECT_EQ(up[0][0][7][4].item<float>(), 3.f);
  // Weight on tap 5 (ky=1, kx=2) reads the right neighbour.
  torch::Tensor right = torch::zeros({1, 9, 8, 8});
  right.select(1, 5).fill_(1);
  EXPECT_EQ(context_upsample(grid, right)[0][0][0][0].item<float>(), 1.f);
}

TEST(SampleAlongX, InterpolatesLinearlyAndReadsZeroOutside) {
  const torch::Tensor row = torch::tensor({10.f, 20.f, 30.f}).view({1, 1, 1, 3});
  const torch::Tensor x = torch::tensor({0.f, 0.5f, 2.f, 3.f, -1.f}).view({1, 1, 5, 1});
  EXPECT_TRUE(torch::allclose(sample_along_x(row, x).flatten(),
                              torch::tensor({10.f, 15.f, 30.f, 0.f, 0.f})));
}

// The pixel loop that inference uses against the official grid_sample path, with disparities
// that reach past both ends of the volume and of the correlation rows.
TEST(GeoLookup, PixelLoopMatchesTheSampler) {
  torch::manual_seed(3);
  for (const auto type : {torch::kFloat32, torch::kDouble}) {
    const auto options = torch::TensorOptions().dtype(type);
    const torch::Tensor left = torch::randn({2, 16, 4, 24}, options);
    const torch::Tensor right = torch::randn({2, 16, 4, 24}, options);
    const torch::Tensor gev = torch::randn({2, 8, 12, 4, 24}, options);
    const CombinedGeoEncodingVolume volume(left, right, gev, /*radius=*/4, /*levels=*/2);
    const torch::Tensor disp = torch::rand({2, 1, 4, 24}, options) * 30 - 8;
    torch::NoGradGuard no_grad;
    const torch::Tensor fused = volume.lookup(disp);
    const torch::Tensor sampled = volume.lookup_sampled(disp);
    ASSERT_EQ(fused.sizes(), sampled.sizes());
    EXPECT_TRUE(fused.is_contiguous(torch::MemoryFormat::ChannelsLast));
    EXPECT_LT((fused - sampled).abs().max().item<double>(), type == torch::kDouble ? 1e-9 : 1e-4);
  }
}

TEST(GeoPyramid, PoolPairsIsTheOfficialPoolBitForBit) {
  torch::manual_seed(4);
  namespace F = torch::nn::functional;
  for (const auto type : {torch::kFloat32, torch::kDouble}) {
    for (const int64_t width : {48, 23}) {  // an odd width drops its last column, as the pool
      const torch::Tensor x = torch::randn({30, 8, 1, width}, torch::TensorOptions().dtype(type));
      const torch::Tensor pooled = pool_pairs(x);
      EXPECT_TRUE(pooled.is_contiguous());
      EXPECT_TRUE(
          torch::equal(pooled, F::avg_pool2d(x, F::AvgPool2dFuncOptions({1, 2}).stride({1, 2}))))
          << width;
    }
  }
}

TEST(GeoLookup, GradientsTakeTheSampler) {
  const torch::Tensor gev = torch::randn({1, 8, 12, 2, 8}).requires_grad_();
  const CombinedGeoEncodingVolume volume(torch::randn({1, 16, 2, 8}), torch::randn({1, 16, 2, 8}),
                                         gev, 4, 2);
  volume.lookup(torch::rand({1, 1, 2, 8}) * 10).sum().backward();
  ASSERT_TRUE(gev.grad().defined());
  EXPECT_GT(gev.grad().abs().sum().item<double>(), 0);
}

TEST(ConvTranspose2d, PhasesAsOneConvolutionMatchLibTorch) {
  torch::manual_seed(5);
  const torch::Tensor weight = torch::randn({6, 5, 4, 4});
  const torch::Tensor bias = torch::randn({5});
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    const torch::Tensor input = torch::randn({2, 6, 7, 9}).contiguous(format);
    for (const torch::Tensor& b : {bias, torch::Tensor()}) {
      const torch::Tensor expected = torch::conv_transpose2d(input, weight, b, 2, 1);
      const torch::Tensor got = conv_transpose2d_k4s2p1(input, weight, b);
      ASSERT_EQ(got.sizes(), expected.sizes());
      EXPECT_LT((got - expected).abs().max().item<double>(), 1e-4);
    }
  }
}

// Eval-mode batch norms with statistics and affine parameters away from the identity, so that a
// fold that dropped or misplaced any of them shows.
template <typename Module>
void randomise_batch_norms(Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& parameter : module->parameters()) parameter.normal_(0.0, 0.5);
  for (auto& buffer : module->named_buffers()) {
    if (buffer.key().find("running_mean") != std::string::npos) buffer.value().normal_(0.0, 0.5);
    if (buffer.key().find("running_var") != std::string::npos) buffer.value().uniform_(0.5, 2.0);
  }
  module->eval();
}

// At inference the batch norm after a transposed or a 3D convolution is folded into it (the
// transposed one into its phased direct weight); with gradients the layers run as they are.
TEST(BasicConv, InferenceFoldsBatchNormWithTheSameResult) {
  torch::manual_seed(8);
  BasicConv2d transposed(ConvSpec{6, 5, 4, 2, 1, /*deconv=*/true}, Norm::kBatch);
  BasicConv3d direct3d(ConvSpec{4, 6, 3, 1, 1}, /*use_bn=*/true);
  BasicConv3d transposed3d(ConvSpec{6, 4, 4, 2, 1, /*deconv=*/true}, /*use_bn=*/true);
  randomise_batch_norms(transposed);
  randomise_batch_norms(direct3d);
  randomise_batch_norms(transposed3d);
  const auto check = [](auto& module, const torch::Tensor& input) {
    torch::Tensor reference;
    {
      torch::AutoGradMode gradients(true);  // the unfolded layers
      reference = module->forward(input);
    }
    torch::NoGradGuard no_grad;
    const torch::Tensor got = module->forward(input);
    ASSERT_EQ(got.sizes(), reference.sizes());
    EXPECT_LT((got - reference).abs().max().item<double>(), 1e-4);
    EXPECT_GT(reference.abs().max().item<double>(), 1.0);
  };
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    check(transposed, torch::randn({2, 6, 7, 9}).contiguous(format));
  }
  check(direct3d, torch::randn({1, 4, 5, 6, 7}));
  check(transposed3d, torch::randn({1, 6, 3, 4, 5}));
}

// The phased weight is derived once per layer and again after the weight changes.
TEST(ConvTranspose2d, LayerSeesItsWeightChange) {
  torch::manual_seed(9);
  torch::nn::ConvTranspose2d layer(torch::nn::ConvTranspose2dOptions(6, 5, 4).stride(2).padding(1));
  const torch::Tensor input = torch::randn({1, 6, 5, 7});
  torch::NoGradGuard no_grad;
  for (int round = 0; round < 2; ++round) {
    const torch::Tensor expected =
        torch::conv_transpose2d(input, layer->weight, layer->bias, 2, 1);
    EXPECT_LT((transposed_forward(*layer, input) - expected).abs().max().item<double>(), 1e-4);
    layer->weight.mul_(-2.0);
  }
}

TEST(Conv3d, OneOutputDepthTapsMatchTheConvolution) {
  torch::manual_seed(6);
  for (const auto type : {torch::kFloat32, torch::kDouble}) {
    const auto options = torch::TensorOptions().dtype(type);
    const torch::Tensor weight = torch::randn({1, 5, 3, 3, 3}, options);
    for (const int64_t depth : {7, 1}) {  // one plane: only the centre depth tap
      const torch::Tensor input = torch::randn({2, 5, depth, 6, 9}, options);
      const torch::Tensor expected = torch::conv3d(input, weight, {}, 1, 1).squeeze(1);
      const torch::Tensor got = one_output_conv3d_3x3x3(input, weight);
      ASSERT_EQ(got.sizes(), expected.sizes());
      EXPECT_LT((got - expected).abs().max().item<double>(), type == torch::kDouble ? 1e-12 : 1e-4);
      EXPECT_GT(expected.abs().max().item<double>(), 1.0);
    }
  }
  // A bf16 input (the classifier's under autocast) is read as bf16 and summed in float32.
  const torch::Tensor weight = torch::randn({1, 8, 3, 3, 3});
  const torch::Tensor input = torch::randn({1, 8, 5, 7, 19}).to(torch::kBFloat16);
  const torch::Tensor expected = torch::conv3d(input.to(torch::kFloat32), weight, {}, 1, 1);
  const torch::Tensor got = one_output_conv3d_3x3x3(input, weight);
  EXPECT_EQ(got.scalar_type(), torch::kFloat32);
  EXPECT_LT((got - expected.squeeze(1)).abs().max().item<double>(), 1e-4);
}

TEST(ConvTranspose3d, PhasesMatchLibTorchWithGradientsAndUnderBf16Autocast) {
  torch::manual_seed(7);
  const torch::Tensor weight = torch::randn({6, 4, 4, 4, 4});
  const torch::Tensor input = torch::randn({1, 6, 3, 5, 4});
  const torch::Tensor expected = torch::conv_transpose3d(input, weight, {}, 2, 1);
  EXPECT_LT((conv_transpose3d_k4s2p1(input, weight) - expected).abs().max().item<double>(), 1e-4);
  // With a bias, gradients (the phases stacked) and without (written into the output's views).
  const torch::Tensor bias = torch::randn({4});
  const torch::Tensor with_bias = torch::conv_transpose3d(input, weight, bias, 2, 1);
  {
    torch::NoGradGuard no_grad;
    EXPECT_LT((conv_transpose3d_k4s2p1(input, weight, bias) - with_bias).abs().max().item<double>(),
              1e-4);
  }
  const torch::Tensor leaf = input.clone().requires_grad_(true);
  const torch::Tensor weight_leaf = weight.clone().requires_grad_(true);
  const torch::Tensor upstream = torch::randn_like(expected);
  (conv_transpose3d_k4s2p1(leaf, weight_leaf, bias) * upstream).sum().backward();
  const torch::Tensor reference_leaf = input.clone().requires_grad_(true);
  const torch::Tensor reference_weight = weight.clone().requires_grad_(true);
  (torch::conv_transpose3d(reference_leaf, reference_weight, bias, 2, 1) * upstream)
      .sum()
      .backward();
  EXPECT_LT((leaf.grad() - reference_leaf.grad()).abs().max().item<double>(), 1e-3);
  EXPECT_LT((weight_leaf.grad() - reference_weight.grad()).abs().max().item<double>(), 1e-3);
  // Under CPU bf16 autocast a bf16 input takes LibTorch's float32 policy, through the phases.
  const bool was_enabled = at::autocast::is_cpu_enabled();
  const at::ScalarType was_type = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(torch::kBFloat16);
  const torch::Tensor bf16 = input.to(torch::kBFloat16);
  const torch::Tensor libtorch = torch::conv_transpose3d(bf16, weight, {}, 2, 1);
  const torch::Tensor got = conv_transpose3d_k4s2p1(bf16, weight);
  at::autocast::set_cpu_enabled(was_enabled);
  at::autocast::set_autocast_cpu_dtype(was_type);
  EXPECT_EQ(libtorch.scalar_type(), torch::kFloat32);
  EXPECT_EQ(got.scalar_type(), torch::kFloat32);
  EXPECT_LT((got - libtorch).abs().max().item<double>(), 1e-4);
}

TEST(Pool2x, CountsZeroPaddingInBorderAverages) {
  const torch::Tensor pooled = pool2x(torch::ones({1, 1, 2, 2}));
  EXPECT_NEAR(pooled.item<float>(), 4.0 / 9.0, 1e-6);
}

TEST(TemporalFusion, IdentityAtInitialisation) {
  TemporalFusion fusion(8, 4);
  const torch::Tensor h = torch::randn({2, 8, 5, 7});
  const torch::Tensor other = torch::randn({2, 8, 5, 7});
  EXPECT_TRUE(torch::equal(fusion->forward(h, other), h));
}

// Inference folds the gate into conv_f and runs the gate's MLP as matrix products, in both
// layouts.
TEST(TemporalFusion, FoldedInferenceMatchesTheConcatenation) {
  torch::manual_seed(11);
  TemporalFusion fusion(24, 4);
  {
    torch::NoGradGuard no_grad;
    for (auto& parameter : fusion->parameters()) parameter.normal_(0.0, 0.3);
  }
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    const torch::Tensor h = (torch::randn({1, 24, 6, 10}) + 0.5).contiguous(format);
    const torch::Tensor other = (torch::randn({1, 24, 6, 10}) - 0.5).contiguous(format);
    torch::Tensor reference;
    {
      torch::AutoGradMode gradients(true);  // the concatenation
      reference = fusion->forward(h, other);
    }
    torch::NoGradGuard no_grad;
    EXPECT_LT((fusion->forward(h, other) - reference).abs().max().item<double>(), 1e-5);
    EXPECT_GT((reference - h).abs().max().item<double>(), 1e-2);
  }
  // Under CPU bf16 autocast the folded weights come in bf16, as autocast would cast them.
  const bool was_enabled = at::autocast::is_cpu_enabled();
  const at::ScalarType was_type = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(torch::kBFloat16);
  const auto channels_last = torch::MemoryFormat::ChannelsLast;
  const torch::Tensor h = (torch::randn({1, 24, 6, 10}) + 0.5).to(torch::kBFloat16);
  const torch::Tensor other = (torch::randn({1, 24, 6, 10}) - 0.5).to(torch::kBFloat16);
  torch::Tensor reference;
  {
    torch::AutoGradMode gradients(true);
    reference = fusion->forward(h.contiguous(channels_last), other.contiguous(channels_last));
  }
  torch::Tensor got;
  {
    torch::NoGradGuard no_grad;
    got = fusion->forward(h.contiguous(channels_last), other.contiguous(channels_last));
  }
  at::autocast::set_cpu_enabled(was_enabled);
  at::autocast::set_autocast_cpu_dtype(was_type);
  EXPECT_EQ(got.scalar_type(), reference.scalar_type());
  EXPECT_LT((got.to(torch::kFloat) - reference.to(torch::kFloat)).abs().max().item<double>(),
            0.02 * reference.to(torch::kFloat).abs().max().item<double>());
}

// The neighbour's statistics kept from its own frame give the fusion it computes by pooling the
// neighbour again, and the statistics the fusion hands on are its result's, in both layouts and
// in bf16 under autocast.
TEST(TemporalFusion, KeptStatisticsGiveTheSameFusionAndHandOnTheResults) {
  torch::manual_seed(14);
  TemporalFusion fusion(24, 4);
  {
    torch::NoGradGuard no_grad;
    for (auto& parameter : fusion->parameters()) parameter.normal_(0.0, 0.3);
  }
  torch::NoGradGuard no_grad;
  const auto check = [&](const torch::Tensor& h, const torch::Tensor& other, double tolerance) {
    const torch::Tensor pooled_again = fusion->forward(h, other);
    torch::Tensor handed_on;
    const torch::Tensor kept = fusion->forward(h, other, channel_statistics(other), &handed_on);
    EXPECT_LT((kept.to(torch::kFloat) - pooled_again.to(torch::kFloat)).abs().max().item<double>(),
              tolerance);
    ASSERT_TRUE(handed_on.defined());
    EXPECT_LT((handed_on - channel_statistics(kept)).abs().max().item<double>(), 1e-5);
    EXPECT_GT((kept.to(torch::kFloat) - h.to(torch::kFloat)).abs().max().item<double>(), 1e-2);
  };
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    check((torch::randn({1, 24, 6, 10}) + 0.5).contiguous(format),
          (torch::randn({1, 24, 6, 10}) - 0.5).contiguous(format), 1e-6);
  }
  const bool was_enabled = at::autocast::is_cpu_enabled();
  const at::ScalarType was_type = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(torch::kBFloat16);
  const auto channels_last = torch::MemoryFormat::ChannelsLast;
  check(torch::randn({1, 24, 6, 10}).to(torch::kBFloat16).contiguous(channels_last),
        torch::randn({1, 24, 6, 10}).to(torch::kBFloat16).contiguous(channels_last), 1e-6);
  at::autocast::set_cpu_enabled(was_enabled);
  at::autocast::set_autocast_cpu_dtype(was_type);
  // With gradients on, the concatenation, and nothing to hand on.
  torch::AutoGradMode gradients(true);
  torch::Tensor handed_on = torch::ones({1});
  fusion->forward(torch::randn({1, 24, 6, 10}), torch::randn({1, 24, 6, 10}), {}, &handed_on);
  EXPECT_FALSE(handed_on.defined());
}

// The folded fusion in float64 (the data-parallel equivalence tests run the model so).
TEST(TemporalFusion, FoldedInferenceInDouble) {
  torch::manual_seed(12);
  TemporalFusion fusion(16, 4);
  fusion->to(torch::kDouble);
  {
    torch::NoGradGuard no_grad;
    for (auto& parameter : fusion->parameters()) parameter.normal_(0.0, 0.3);
  }
  const auto options = torch::TensorOptions().dtype(torch::kDouble);
  const torch::Tensor h = torch::randn({1, 16, 5, 7}, options);
  const torch::Tensor other = torch::randn({1, 16, 5, 7}, options);
  const torch::Tensor reference = fusion->forward(h, other);  // gradients on: the concatenation
  torch::NoGradGuard no_grad;
  const torch::Tensor got = fusion->forward(h, other);
  EXPECT_EQ(got.scalar_type(), torch::kDouble);
  EXPECT_LT((got - reference).abs().max().item<double>(), 1e-12);
}

TEST(DispHead, InferenceTapsMatchTheConvolution) {
  torch::manual_seed(13);
  DispHead head(24, 32);
  const torch::Tensor x = torch::randn({2, 24, 9, 11});
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    const torch::Tensor input = x.contiguous(format);
    const torch::Tensor reference = head->forward(input);  // gradients on: the 3x3 convolution
    torch::NoGradGuard no_grad;
    const torch::Tensor got = head->forward(input);
    ASSERT_EQ(got.sizes(), reference.sizes());
    EXPECT_LT((got - reference).abs().max().item<double>(), 1e-5);
    EXPECT_GT(reference.abs().max().item<double>(), 1e-2);  // not a comparison of zeros
  }
}

// Inference stacks the z and r convolutions and writes r h over the concatenation's state
// channels instead of concatenating again.
TEST(ConvGru, InferenceReusesTheConcatenationWithTheSameResult) {
  torch::manual_seed(15);
  ConvGRU gru(8, 12);
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    const auto input = [&](int64_t channels) {
      return torch::randn({2, channels, 5, 7}).contiguous(format);
    };
    const torch::Tensor h = input(8);
    const std::vector<torch::Tensor> inputs{input(5), input(7)};
    // Apart, and as chunks of one tensor (the network's cz, cr, cq): inference adds cz and cr
    // to its stacked z and r convolution as one view of the chunks, or concatenates them.
    const std::vector<torch::Tensor> chunks = input(24).chunk(3, 1);
    for (const GruContext& context : {GruContext{input(8), input(8), input(8)},
                                      GruContext{chunks[0], chunks[1], chunks[2]}}) {
      torch::Tensor reference;
      {
        torch::AutoGradMode gradients(true);  // the training formulation
        reference = gru->forward(h, context, inputs);
      }
      torch::NoGradGuard no_grad;
      const torch::Tensor h_before = h.clone();
      const torch::Tensor got = gru->forward(h, context, inputs);
      EXPECT_LT((got - reference).abs().max().item<double>(), 1e-6);
      EXPECT_TRUE(torch::equal(h, h_before));  // the caller's state is not written over
      EXPECT_GT((reference - h).abs().max().item<double>(), 1e-2);
    }
  }
}

// Inference pads the 127-output convolution to 128 and writes the disparity into the spare one.
TEST(MotionEncoder, InferenceWritesTheDisparityIntoThePaddedOutput) {
  torch::manual_seed(16);
  MotionEncoder encoder(18);
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    const torch::Tensor disp = torch::rand({2, 1, 6, 10}) * 20;
    const torch::Tensor geo = torch::randn({2, 18, 6, 10}).contiguous(format);
    const torch::Tensor reference = encoder->forward(disp, geo);  // gradients on: concatenation
    torch::NoGradGuard no_grad;
    const torch::Tensor got = encoder->forward(disp, geo);
    ASSERT_EQ(got.sizes(), reference.sizes());
    EXPECT_LT((got - reference).abs().max().item<double>(), 1e-5);
    EXPECT_TRUE(torch::equal(got.select(1, 127), disp.select(1, 0)));
    EXPECT_GT(reference.narrow(1, 0, 127).abs().max().item<double>(), 1e-2);
  }
}

TEST(TisStereo, InferenceEncodesBothViewsAsOneBatchWithTheSameResult) {
  torch::manual_seed(14);
  TisStereo network(TisOptions::small());
  network->eval();
  const torch::Tensor left = torch::rand({2, 3, 64, 96}) * 255;  // two pairs: halves stay apart
  const torch::Tensor right = torch::roll(left, -3, 3);
  for (const bool channels_last : {false, true}) {
    network->set_channels_last(channels_last);
    // Gradients on: the official two passes; off: one batch of both views (BatchNorm folded).
    const FrameEncoding two = network->encode(left, right, Outputs::kInference);
    torch::NoGradGuard no_grad;
    const FrameEncoding one = network->encode(left, right, Outputs::kInference);
    EXPECT_LT((one.init_disp - two.init_disp).abs().max().item<double>(), 1e-4) << channels_last;
    EXPECT_LT((one.stem_2x - two.stem_2x).abs().max().item<double>(), 1e-4) << channels_last;
    EXPECT_LT((one.net[0] - two.net[0]).abs().max().item<double>(), 1e-4) << channels_last;
    EXPECT_GT(two.init_disp.abs().max().item<double>(), 1e-3);
  }
}

TEST(TemporalFusion, ChannelAttentionGateFollowsPooledStatistics) {
  ChannelAttention attention(4, 2);
  const torch::Tensor x = torch::randn({1, 4, 3, 3});
  EXPECT_TRUE(torch::allclose(attention->forward(x), x * 0.5));
  {
    torch::NoGradGuard no_grad;
    attention->fc2->bias.fill_(1.0);  // gate = sigmoid(1 + 1) for every channel
  }
  EXPECT_TRUE(torch::allclose(attention->forward(x), x * (1.0 / (1.0 + std::exp(-2.0)))));
}

TEST(TisStereo, OfficialParameterCount) {
  TisStereo network(TisOptions::official());
  EXPECT_EQ(network->igev_parameter_count(), 12598114);
  EXPECT_GT(network->fusion_parameter_count(), 0);
  std::cout << "IGEV-Stereo parameters: " << network->igev_parameter_count()
            << ", temporal fusion parameters: " << network->fusion_parameter_count() << "\n";
  RecordProperty("igev_parameters", std::to_string(network->igev_parameter_count()));
  RecordProperty("fusion_parameters", std::to_string(network->fusion_parameter_count()));
}

TEST(TisStereo, FreezeBatchNormLeavesOnly3dInTraining) {
  TisStereo network(TisOptions::small());
  network->train();
  network->freeze_batchnorm2d();
  int frozen = 0, training3d = 0;
  for (const auto& module : network->modules(false)) {
    if (auto* bn = module->as<torch::nn::BatchNorm2d>()) frozen += bn->is_training() ? 0 : 1;
    if (auto* bn = module->as<torch::nn::BatchNorm3d>()) training3d += bn->is_training() ? 1 : 0;
  }
  EXPECT_EQ(frozen, 89);  // MobileNet, cnet, FeatureAtt, spx_2_gru (blueprint section 2.4)
  EXPECT_EQ(training3d, 16);
}

TEST(TisOptions, RejectsImpossibleArchitectures) {
  TisOptions options;
  options.n_gru_layers = 4;
  EXPECT_THROW(options.validate(), std::invalid_argument);
  options = {};
  options.max_disp = 100;
  EXPECT_THROW(options.validate(), std::invalid_argument);
  options = {};
  options.hidden_dims = {128, 128};
  EXPECT_THROW(options.validate(), std::invalid_argument);
  EXPECT_THROW(TisOptions::preset("huge"), std::invalid_argument);
  EXPECT_NO_THROW(TisOptions::preset("small").validate());
}

TEST(TisOptions, FewerGruLevelsStillRun) {
  TisOptions options = TisOptions::small();
  options.n_gru_layers = 2;
  TisStereo network(options);
  network->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor image = torch::rand({1, 3, 64, 64}) * 255;
  EXPECT_EQ(network->forward(image, image, 2).final().sizes(),
            (std::vector<int64_t>{1, 1, 64, 64}));
}

}  // namespace
}  // namespace tistsl::model
