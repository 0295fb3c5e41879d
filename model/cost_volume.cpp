#include "model/cost_volume.h"

namespace tistsl::model {

namespace nn = torch::nn;

namespace {

ConvSpec conv3(int64_t in, int64_t out, int64_t stride = 1) { return {in, out, 3, stride, 1}; }

ConvSpec up4(int64_t in, int64_t out) { return {in, out, 4, 2, 1, /*deconv=*/true}; }

nn::Sequential down_stage(int64_t in, int64_t out) {
  return nn::Sequential(BasicConv3d(conv3(in, out, 2)), BasicConv3d(conv3(out, out)));
}

nn::Sequential aggregation(int64_t in, int64_t out) {
  return nn::Sequential(BasicConv3d(ConvSpec{in, out, 1, 1, 0}), BasicConv3d(conv3(out, out)),
                        BasicConv3d(conv3(out, out)));
}

}  // namespace

torch::Tensor build_gwc_volume(const torch::Tensor& left, const torch::Tensor& right, int64_t bins,
                               int64_t groups) {
  const int64_t b = left.size(0), c = left.size(1), h = left.size(2), w = left.size(3);
  TORCH_CHECK(c % groups == 0, "feature channels ", c, " are not divisible by ", groups, " groups");
  torch::Tensor volume = left.new_zeros({b, groups, bins, h, w});
  using torch::indexing::None;
  using torch::indexing::Slice;
  for (int64_t d = 0; d < bins && d < w; ++d) {
    // [B,C,H,W-d] -> [B,G,C/G,H,W-d] -> mean over the group's channels
    const torch::Tensor product = left.index({Slice(), Slice(), Slice(), Slice(d, None)}) *
                                  right.index({Slice(), Slice(), Slice(), Slice(0, w - d)});
    volume.index_put_({Slice(), Slice(), d, Slice(), Slice(d, None)},
                      product.view({b, groups, c / groups, h, w - d}).mean(2));
  }
  return volume;
}

torch::Tensor disparity_regression(const torch::Tensor& probability) {
  const int64_t bins = probability.size(1);
  const torch::Tensor values = torch::arange(bins, probability.options()).view({1, bins, 1, 1});
  return torch::sum(probability * values, 1, /*keepdim=*/true);
}

HourglassImpl::HourglassImpl(int64_t c) {
  conv1 = register_module("conv1", down_stage(c, 2 * c));
  conv2 = register_module("conv2", down_stage(2 * c, 4 * c));
  conv3 = register_module("conv3", down_stage(4 * c, 6 * c));
  conv3_up = register_module("conv3_up", BasicConv3d(up4(6 * c, 4 * c)));
  conv2_up = register_module("conv2_up", BasicConv3d(up4(4 * c, 2 * c)));
  conv1_up = register_module("conv1_up", BasicConv3d(up4(2 * c, 8), /*use_bn=*/false,
                                                     /*relu=*/false));
  agg_0 = register_module("agg_0", aggregation(8 * c, 4 * c));
  agg_1 = register_module("agg_1", aggregation(4 * c, 2 * c));
  feature_att_8 = register_module("feature_att_8", FeatureAtt(2 * c, 64));
  feature_att_16 = register_module("feature_att_16", FeatureAtt(4 * c, 192));
  feature_att_32 = register_module("feature_att_32", FeatureAtt(6 * c, 160));
  feature_att_up_16 = register_module("feature_att_up_16", FeatureAtt(4 * c, 192));
  feature_att_up_8 = register_module("feature_att_up_8", FeatureAtt(2 * c, 64));
}

torch::Tensor HourglassImpl::forward(const torch::Tensor& volume,
                                     const std::vector<torch::Tensor>& features) {
  const torch::Tensor c1 = feature_att_8->forward(conv1->forward(volume), features[1]);
  const torch::Tensor c2 = feature_att_16->forward(conv2->forward(c1), features[2]);
  const torch::Tensor c3 = feature_att_32->forward(conv3->forward(c2), features[3]);
  torch::Tensor up2 = agg_0->forward(torch::cat({conv3_up->forward(c3), c2}, 1));
  up2 = feature_att_up_16->forward(up2, features[2]);
  torch::Tensor up1 = agg_1->forward(torch::cat({conv2_up->forward(up2), c1}, 1));
  up1 = feature_att_up_8->forward(up1, features[1]);
  return conv1_up->forward(up1);
}

}  // namespace tistsl::model
