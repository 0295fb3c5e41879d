#include "stages/training/data_parallel.h"

#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <glog/logging.h>

#include <chrono>
#include <functional>
#include <map>
#include <regex>
#include <stdexcept>

#include "model/sync_batch_norm.h"
#include "stages/training/trainer.h"

namespace tistsl::stages {

namespace {

using Milliseconds = std::chrono::milliseconds;

// The first line of an exception's message (c10 errors carry a backtrace after it).
std::string first_line(const std::exception& error) {
  const auto* c10_error = dynamic_cast<const c10::Error*>(&error);
  const std::string text = c10_error ? c10_error->what_without_backtrace() : error.what();
  return text.substr(0, text.find('\n'));
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

c10::intrusive_ptr<c10d::Store> open_store(const StoreAddress& address,
                                           const DataParallelOptions& options,
                                           Milliseconds timeout) {
  if (!address.tcp) {
    auto store = c10::make_intrusive<c10d::FileStore>(address.path, options.world_size);
    store->setTimeout(timeout);
    return store;
  }
  c10d::TCPStoreOptions tcp;
  tcp.port = static_cast<std::uint16_t>(address.port);
  tcp.isServer = options.rank == 0;
  tcp.numWorkers = static_cast<std::size_t>(options.world_size);
  tcp.timeout = timeout;
  return c10::make_intrusive<c10d::TCPStore>(address.host, tcp);
}

c10::intrusive_ptr<c10d::ProcessGroup> open_group(const std::string& backend,
                                                  const c10::intrusive_ptr<c10d::Store>& store,
                                                  const StoreAddress& address,
                                                  const DataParallelOptions& options,
                                                  Milliseconds timeout) {
#ifdef USE_C10D_NCCL
  if (backend == "nccl") {
    auto nccl = c10d::ProcessGroupNCCL::Options::create();
    nccl->timeout = timeout;
    return c10::make_intrusive<c10d::ProcessGroupNCCL>(store, options.rank, options.world_size,
                                                       nccl);
  }
#endif
  if (backend != "gloo") throw std::logic_error("data parallel: no backend '" + backend + "'");
  auto gloo = c10d::ProcessGroupGloo::Options::create(timeout);
  // Ranks that meet on a loopback TCP store are all on this machine: talk over loopback too.
  gloo->devices.push_back(address.tcp && is_loopback(address.host)
                              ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                              : c10d::ProcessGroupGloo::createDefaultDevice());
  return c10::make_intrusive<c10d::ProcessGroupGloo>(store, options.rank, options.world_size, gloo);
}

void validate(const DataParallelOptions& options) {
  if (options.world_size < 1) {
    throw std::invalid_argument("data parallel: world size must be >= 1, got " +
                                std::to_string(options.world_size));
  }
  if (options.rank < 0 || options.rank >= options.world_size) {
    throw std::invalid_argument("data parallel: rank must be in [0, " +
                                std::to_string(options.world_size) + "), got " +
                                std::to_string(options.rank));
  }
  if (!(options.timeout_seconds > 0)) {
    throw std::invalid_argument("data parallel: timeout must be > 0 s");
  }
}

// Tensors of one dtype, flattened into one contiguous bucket, and back.
torch::Tensor flatten(const std::vector<torch::Tensor>& tensors) {
  std::vector<torch::Tensor> flat;
  for (const torch::Tensor& tensor : tensors) flat.push_back(tensor.detach().reshape({-1}));
  return torch::cat(flat);
}

void unflatten(const torch::Tensor& bucket, const std::vector<torch::Tensor>& tensors) {
  int64_t offset = 0;
  for (const torch::Tensor& tensor : tensors) {
    const int64_t n = tensor.numel();
    tensor.detach().copy_(bucket.slice(0, offset, offset + n).view(tensor.sizes()));
    offset += n;
  }
}

// The defined tensors grouped by dtype, in their order.
std::map<torch::ScalarType, std::vector<torch::Tensor>> by_dtype(
    const std::vector<torch::Tensor>& tensors) {
  std::map<torch::ScalarType, std::vector<torch::Tensor>> groups;
  for (const torch::Tensor& tensor : tensors) {
    if (tensor.defined() && tensor.numel() > 0) groups[tensor.scalar_type()].push_back(tensor);
  }
  return groups;
}

}  // namespace

struct DataParallel::Group {
  std::string store_text;
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroup> group;
  torch::Device device = torch::kCPU;

  // Runs one collective and waits for it; a failure (a rank gone, a timeout) becomes one line.
  void run(const std::string& what, const std::function<c10::intrusive_ptr<c10d::Work>()>& start,
           int rank) {
    try {
      start()->wait();
    } catch (const std::exception& error) {
      throw std::runtime_error("data-parallel " + what + " failed on rank " + std::to_string(rank) +
                               ": " + first_line(error));
    }
  }
};

StoreAddress parse_store_address(const std::string& text) {
  static const std::regex tcp(R"(tcp:([^:]+):(\d{1,5}))");
  std::smatch match;
  StoreAddress address;
  if (text.rfind("file:", 0) == 0 && text.size() > 5) {
    address.path = text.substr(5);
    return address;
  }
  if (std::regex_match(text, match, tcp)) {
    address.tcp = true;
    address.host = match[1].str();
    address.port = std::stoi(match[2].str());
    if (address.port >= 1 && address.port <= 65535) return address;
  }
  throw std::invalid_argument("--dist-store must be file:PATH or tcp:HOST:PORT (port 1..65535), " +
                              std::string("got '") + text + "'");
}

std::string data_parallel_backend(torch::Device device) {
  if (device.is_cpu()) return "gloo";
  if (device.is_cuda()) {
#ifdef USE_C10D_NCCL
    return "nccl";
#else
    throw std::runtime_error("--device " + device.str() + ": data-parallel training on cuda " +
                             "needs NCCL, which this build lacks (configure with TISTSL_NCCL=ON " +
                             "against a CUDA LibTorch); use --device cpu for Gloo");
#endif
  }
  throw std::runtime_error("--device " + device.str() + ": no data-parallel backend for it");
}

DataParallel::DataParallel(const DataParallelOptions& options, torch::Device device)
    : options_(options), group_(std::make_unique<Group>()) {
  validate(options);
  const StoreAddress address = parse_store_address(options.store);
  const std::string backend = data_parallel_backend(device);
  const Milliseconds timeout(static_cast<int64_t>(options.timeout_seconds * 1000.0));
  group_->store_text = options.store;
  group_->device = device;
  // c10d also logs a failed rendezvous through glog; the exception below says it in one line.
  const int log_level = FLAGS_minloglevel;
  FLAGS_minloglevel = google::GLOG_FATAL;
  try {
    group_->store = open_store(address, options, timeout);
    group_->group = open_group(backend, group_->store, address, options, timeout);
    FLAGS_minloglevel = log_level;
  } catch (const std::exception& error) {
    FLAGS_minloglevel = log_level;
    char seconds[32];
    std::snprintf(seconds, sizeof(seconds), "%g", options.timeout_seconds);
    throw std::runtime_error("distributed store '" + options.store + "': rank " +
                             std::to_string(options.rank) + " of " +
                             std::to_string(options.world_size) + " did not meet the other ranks " +
                             "within " + seconds + " s (" + first_line(error) + ")");
  }
}

DataParallel::~DataParallel() = default;

void DataParallel::broadcast(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> tensors = module.parameters();
  for (const torch::Tensor& buffer : module.buffers()) tensors.push_back(buffer);
  for (const auto& [dtype, group] : by_dtype(tensors)) {
    std::vector<torch::Tensor> bucket{flatten(group)};
    group_->run(
        "broadcast", [&] { return group_->group->broadcast(bucket, c10d::BroadcastOptions()); },
        options_.rank);
    unflatten(bucket[0], group);
  }
}

void DataParallel::all_reduce_mean(const std::vector<torch::Tensor>& tensors) {
  torch::NoGradGuard no_grad;
  for (const auto& [dtype, group] : by_dtype(tensors)) {
    if (!c10::isFloatingType(dtype)) {
      throw std::invalid_argument("data-parallel mean: tensors must be floating point, got " +
                                  std::string(c10::toString(dtype)));
    }
    std::vector<torch::Tensor> bucket{flatten(group)};
    group_->run(
        "all-reduce", [&] { return group_->group->allreduce(bucket, c10d::AllreduceOptions()); },
        options_.rank);
    bucket[0].div_(static_cast<double>(options_.world_size));
    unflatten(bucket[0], group);
  }
}

torch::Tensor DataParallel::sum(const torch::Tensor& local) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> bucket{local.detach().contiguous().clone()};
  group_->run(
      "all-reduce", [&] { return group_->group->allreduce(bucket, c10d::AllreduceOptions()); },
      options_.rank);
  return bucket[0];
}

std::vector<double> DataParallel::all_reduce_mean(const std::vector<double>& values) {
  if (values.empty()) return {};
  torch::Tensor tensor =
      torch::tensor(values, torch::TensorOptions().dtype(torch::kDouble)).to(group_->device);
  all_reduce_mean(std::vector<torch::Tensor>{tensor});
  tensor = tensor.cpu();
  return {tensor.data_ptr<double>(), tensor.data_ptr<double>() + tensor.numel()};
}

void DataParallel::barrier() {
  group_->run(
      "barrier", [&] { return group_->group->barrier(c10d::BarrierOptions()); }, options_.rank);
}

void attach_data_parallel(DataParallel& parallel, Trainer& trainer) {
  parallel.broadcast(*trainer.student());
  if (trainer.has_teacher()) parallel.broadcast(*trainer.teacher());
  model::synchronize_batch_norm3d(
      *trainer.student(), [&parallel](const torch::Tensor& local) { return parallel.sum(local); });
  trainer.gradient_hook = [&parallel](const std::vector<torch::Tensor>& parameters) {
    std::vector<torch::Tensor> gradients;
    for (const torch::Tensor& parameter : parameters) gradients.push_back(parameter.grad());
    parallel.all_reduce_mean(gradients);
  };
}

void reduce_step_result(DataParallel& parallel, StepResult& result) {
  const std::vector<double> mean = parallel.all_reduce_mean(
      {result.loss, result.image_loss, result.video_loss, result.epe.value_or(0.0),
       result.confidence.value_or(0.0), result.keyframe_loss});
  result.loss = mean[0];
  result.image_loss = mean[1];
  result.video_loss = mean[2];
  if (result.epe) result.epe = mean[3];
  if (result.confidence) result.confidence = mean[4];
  result.keyframe_loss = mean[5];
  result.pairs *= parallel.world_size();
}

}  // namespace tistsl::stages
