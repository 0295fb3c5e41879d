#include "model/weights.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "model/safetensors.h"
#include "tests/test_paths.h"

namespace tistsl::model {
namespace {

namespace nn = torch::nn;

// A residual-block-like module: its `downsample.1` is what official files also call `norm3`, and
// `fusion` stands for the temporal fusion that official checkpoints lack.
struct TinyNetImpl : nn::Module {
  TinyNetImpl() {
    conv = register_module("conv", nn::Conv2d(nn::Conv2dOptions(3, 4, 3)));
    norm = register_module("norm", nn::BatchNorm2d(4));
    downsample = register_module(
        "downsample",
        nn::Sequential(nn::Conv2d(nn::Conv2dOptions(4, 8, 1).bias(false)), nn::BatchNorm2d(8)));
    fusion = register_module("fusion", nn::ModuleList(nn::Conv2d(nn::Conv2dOptions(8, 8, 1))));
  }

  nn::Conv2d conv{nullptr};
  nn::BatchNorm2d norm{nullptr};
  nn::Sequential downsample{nullptr};
  nn::ModuleList fusion{nullptr};
};
TORCH_MODULE(TinyNet);

const std::vector<std::string> kTinyKeys = {
    "conv.weight",
    "conv.bias",
    "norm.weight",
    "norm.bias",
    "norm.running_mean",
    "norm.running_var",
    "downsample.0.weight",
    "downsample.1.weight",
    "downsample.1.bias",
    "downsample.1.running_mean",
    "downsample.1.running_var",
    "fusion.0.weight",
    "fusion.0.bias",
};

// Fills every parameter and buffer with fresh random values (variances positive).
void randomize(nn::Module& model) {
  torch::NoGradGuard no_grad;
  for (auto& [key, tensor] : named_state(model)) tensor.copy_(torch::rand(tensor.sizes()) + 0.5);
}

std::map<std::string, torch::Tensor> state_of(const nn::Module& model) {
  std::map<std::string, torch::Tensor> state;
  for (const auto& [key, tensor] : named_state(model)) state[key] = tensor.detach().clone();
  return state;
}

// The one-line message of the std::runtime_error that loading `state` throws.
std::string load_error(nn::Module& model, const std::map<std::string, torch::Tensor>& state) {
  try {
    load_state(model, state, "tiny.safetensors");
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("weights 'tiny.safetensors': ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    return message;
  }
  ADD_FAILURE() << "loading did not throw";
  return "";
}

void expect_contains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(Weights, NamedStateListsParametersAndBuffersWithoutBatchCounters) {
  TinyNet model;
  std::vector<std::string> keys;
  for (const auto& [key, tensor] : named_state(*model)) keys.push_back(key);
  EXPECT_EQ(keys, kTinyKeys);
}

TEST(Weights, SaveLoadRoundTripRestoresValuesInPlace) {
  TinyNet source, target;
  randomize(*source);
  const std::string path = tistsl::testing::scratch_dir("weights") + "/tiny.safetensors";
  save_weights(*source, path, {{"note", "test"}});
  const void* before = target->conv->weight.data_ptr();
  const LoadReport report = load_weights(*target, path);
  EXPECT_FALSE(report.official_checkpoint);
  EXPECT_EQ(report.summary, "loaded 13 tensors from '" + path + "'");
  EXPECT_EQ(target->conv->weight.data_ptr(), before);
  EXPECT_TRUE(target->conv->weight.requires_grad());
  const auto expected = state_of(*source);
  for (const auto& [key, tensor] : named_state(*target)) {
    EXPECT_TRUE(torch::equal(tensor, expected.at(key))) << key;
  }
  EXPECT_EQ(read_safetensors(path).metadata.at("note"), "test");
}

TEST(Weights, SaveWritesOfficialNorm3AliasAndFloat32) {
  TinyNet model;
  randomize(*model);
  model->to(torch::kFloat64);
  const std::string path = tistsl::testing::scratch_dir("weights") + "/tiny.safetensors";
  save_weights(*model, path);
  const SafetensorsFile file = read_safetensors(path);
  EXPECT_EQ(file.tensors.size(), kTinyKeys.size() + 4);
  for (const std::string suffix : {"weight", "bias", "running_mean", "running_var"}) {
    const torch::Tensor& alias = file.tensors.at("norm3." + suffix);
    EXPECT_TRUE(torch::equal(alias, file.tensors.at("downsample.1." + suffix))) << suffix;
  }
  for (const auto& [key, tensor] : file.tensors) EXPECT_EQ(tensor.scalar_type(), torch::kFloat32);
}

TEST(Weights, LoadsFilesWithTheNorm3AliasAndOtherFloatingDtypes) {
  TinyNet source, target;
  randomize(*source);
  auto state = state_of(*source);
  for (const std::string suffix : {"weight", "bias", "running_mean", "running_var"}) {
    state["norm3." + suffix] = torch::full_like(state.at("downsample.1." + suffix), 99.0);
  }
  state["conv.weight"] = state.at("conv.weight").to(torch::kFloat16);
  state["norm.num_batches_tracked"] = torch::tensor(7, torch::kInt64);
  load_state(*target, state, "tiny.safetensors");
  EXPECT_TRUE(torch::equal(target->downsample[1]->as<nn::BatchNorm2d>()->weight,
                           state.at("downsample.1.weight")));
  EXPECT_EQ(target->conv->weight.scalar_type(), torch::kFloat32);
  EXPECT_TRUE(torch::equal(target->conv->weight, state.at("conv.weight").to(torch::kFloat32)));
}

TEST(Weights, MissingKeyIsNamed) {
  TinyNet model;
  auto state = state_of(*model);
  state.erase("norm.running_var");
  EXPECT_EQ(load_error(*model, state),
            "weights 'tiny.safetensors': 1 missing key (norm.running_var)");
}

TEST(Weights, UnexpectedKeyIsNamed) {
  TinyNet model;
  auto state = state_of(*model);
  state["head.weight"] = torch::ones({1});
  state["conv.norm3.weight"] = torch::ones({4});
  EXPECT_EQ(load_error(*model, state),
            "weights 'tiny.safetensors': 2 unexpected keys (conv.norm3.weight, head.weight)");
}

TEST(Weights, MisshapedKeyIsNamedWithBothShapes) {
  TinyNet model;
  auto state = state_of(*model);
  state["conv.weight"] = torch::zeros({4, 3, 2, 2});
  state["norm3.bias"] = torch::zeros({9});
  EXPECT_EQ(load_error(*model, state),
            "weights 'tiny.safetensors': 2 shape mismatches (conv.weight: file [4,3,2,2] model "
            "[4,3,3,3], norm3.bias: file [9] model [8])");
}

TEST(Weights, IntegerFileTensorForFloatingParameterIsADtypeMismatch) {
  TinyNet model;
  auto state = state_of(*model);
  state["conv.bias"] = torch::zeros({4}, torch::kInt64);
  EXPECT_EQ(load_error(*model, state),
            "weights 'tiny.safetensors': 1 dtype mismatch (conv.bias: file Long model Float)");
}

TEST(Weights, EveryProblemIsReportedTogetherAndNothingIsLoaded) {
  TinyNet model;
  const auto original = state_of(*model);
  auto state = original;
  for (auto& [key, tensor] : state) tensor = tensor + 1;
  state.erase("conv.bias");
  state.erase("fusion.0.bias");
  state["extra"] = torch::ones({1});
  state["norm.weight"] = torch::ones({5});
  const std::string message = load_error(*model, state);
  EXPECT_EQ(message,
            "weights 'tiny.safetensors': 2 missing keys (conv.bias, fusion.0.bias), "
            "1 unexpected key (extra), 1 shape mismatch (norm.weight: file [5] model [4])");
  for (const auto& [key, tensor] : named_state(*model)) {
    EXPECT_TRUE(torch::equal(tensor, original.at(key))) << key;
  }
}

TEST(Weights, ManyMissingKeysAreListedUpToTwelve) {
  nn::Sequential model;
  for (int i = 0; i < 10; ++i) model->push_back(nn::Linear(2, 2));
  const std::string message = load_error(*model, {});
  expect_contains(message, "20 missing keys (0.weight, 0.bias, 1.weight, ");
  expect_contains(message, ", 5.weight, 5.bias, ... and 8 more)");
}

TEST(Weights, OfficialCheckpointWithoutFusionKeysLeavesFusionUntouched) {
  TinyNet source, target;
  randomize(*source);
  auto state = state_of(*source);
  state.erase("fusion.0.weight");
  state.erase("fusion.0.bias");
  const std::string path = tistsl::testing::scratch_dir("weights") + "/official.safetensors";
  write_safetensors(path, {state.begin(), state.end()});
  const torch::Tensor fusion_before = target->fusion[0]->as<nn::Conv2d>()->weight.clone();
  const LoadReport report = load_weights(*target, path);
  EXPECT_TRUE(report.official_checkpoint);
  EXPECT_EQ(report.summary, "'" + path +
                                "' is an official IGEV-Stereo checkpoint: loaded 11 tensors, "
                                "temporal fusion left at its identity initialisation");
  EXPECT_TRUE(torch::equal(target->fusion[0]->as<nn::Conv2d>()->weight, fusion_before));
  EXPECT_TRUE(torch::equal(target->conv->weight, state.at("conv.weight")));
}

TEST(Weights, PartialFusionKeysAreMissingKeys) {
  TinyNet model;
  auto state = state_of(*model);
  state.erase("fusion.0.bias");
  EXPECT_EQ(load_error(*model, state), "weights 'tiny.safetensors': 1 missing key (fusion.0.bias)");
}

TEST(Weights, OfficialCheckpointStillNeedsEveryOtherKey) {
  TinyNet model;
  auto state = state_of(*model);
  state.erase("fusion.0.weight");
  state.erase("fusion.0.bias");
  state.erase("conv.weight");
  EXPECT_EQ(load_error(*model, state), "weights 'tiny.safetensors': 1 missing key (conv.weight)");
}

TEST(Weights, BadFilePathIsOneLineErrorNamingTheFile) {
  TinyNet model;
  const std::string path = tistsl::testing::scratch_dir("weights") + "/absent.safetensors";
  try {
    load_weights(*model, path);
    ADD_FAILURE() << "loading a missing file did not throw";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    expect_contains(message, "'" + path + "'");
    expect_contains(message, "no such file");
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace tistsl::model
