#include "model/fusion_kernels.h"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>
#include <c10/util/BFloat16.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "model/onednn_common.h"
#include "model/vector_clones.h"

namespace tistsl::model {

namespace {

// bf16 as a uint16_t: widened as c10::BFloat16 widens it (a shift), narrowed to nearest even as
// c10's round_to_nearest_even does, without its NaN test (our states hold no NaNs to preserve),
// which cost the bf16 add pass 14%. Both in loops GCC vectorises.
inline float widen(float v) { return v; }
inline float widen(uint16_t v) { return c10::detail::f32_from_bits(v); }
template <typename T>
T narrow(float v);
template <>
inline float narrow<float>(float v) {
  return v;
}
template <>
inline uint16_t narrow<uint16_t>(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return static_cast<uint16_t>((bits + (((bits >> 16) & 1u) + 0x7fffu)) >> 16);
}

constexpr float kLowest = -std::numeric_limits<float>::infinity();

// What a pass adds to x in place before it pools it: nothing, another tensor of x's type and
// layout, or one value per channel.
template <typename T>
struct Addend {
  const T* tensor = nullptr;
  const float* bias = nullptr;
};

// Channels-last rows of `channels` values: sum[c] and max[c] updated with each row's values, after
// the addend is added to them in place.
template <typename T>
TISTSL_VECTOR_CLONES void pool_rows(T* __restrict x, Addend<T> add, int64_t rows,
                                    int64_t channels, float* __restrict sum,
                                    float* __restrict max) {
  const T* __restrict addend = add.tensor;
  const float* __restrict bias = add.bias;
  for (int64_t r = 0; r < rows; ++r) {
    T* __restrict row = x + r * channels;
    if (bias != nullptr) {
      for (int64_t c = 0; c < channels; ++c) {
        const T v = narrow<T>(widen(row[c]) + bias[c]);
        row[c] = v;
        const float f = widen(v);
        sum[c] += f;
        max[c] = f > max[c] ? f : max[c];
      }
    } else if (addend != nullptr) {
      const T* __restrict other = addend + r * channels;
      for (int64_t c = 0; c < channels; ++c) {
        const T v = narrow<T>(widen(row[c]) + widen(other[c]));
        row[c] = v;
        const float f = widen(v);
        sum[c] += f;
        max[c] = f > max[c] ? f : max[c];
      }
    } else {
      for (int64_t c = 0; c < channels; ++c) {
        const float f = widen(row[c]);
        sum[c] += f;
        max[c] = f > max[c] ? f : max[c];
      }
    }
  }
}

// One NCHW plane of `count` values, in sixteen lanes of partial sums and maxima so that the loop
// vectorises without reassociating one sum; each lane's sum goes to double every 256 values.
constexpr int64_t kLanes = 16;

template <typename T>
TISTSL_VECTOR_CLONES void pool_plane(T* __restrict x, const T* __restrict addend, float bias,
                                     int64_t count, double* sum, float* max) {
  float lane_sum[kLanes] = {};
  float lane_max[kLanes];
  std::fill(lane_max, lane_max + kLanes, kLowest);
  double total = 0.0;
  const int64_t whole = count - count % kLanes;
  int64_t i = 0;
  while (i < whole) {
    const int64_t block_end = std::min(whole, i + 256 * kLanes);
    for (; i < block_end; i += kLanes) {
      for (int64_t j = 0; j < kLanes; ++j) {
        T v = x[i + j];
        if (addend != nullptr) {
          v = narrow<T>(widen(v) + widen(addend[i + j]));
          x[i + j] = v;
        } else if (bias != 0.0f) {
          v = narrow<T>(widen(v) + bias);
          x[i + j] = v;
        }
        const float f = widen(v);
        lane_sum[j] += f;
        lane_max[j] = f > lane_max[j] ? f : lane_max[j];
      }
    }
    for (int64_t j = 0; j < kLanes; ++j) {
      total += lane_sum[j];
      lane_sum[j] = 0.0f;
    }
  }
  float m = kLowest;
  for (int64_t j = 0; j < kLanes; ++j) m = lane_max[j] > m ? lane_max[j] : m;
  for (; i < count; ++i) {
    T v = x[i];
    if (addend != nullptr) {
      v = narrow<T>(widen(v) + widen(addend[i]));
      x[i] = v;
    } else if (bias != 0.0f) {
      v = narrow<T>(widen(v) + bias);
      x[i] = v;
    }
    const float f = widen(v);
    total += f;
    m = f > m ? f : m;
  }
  *sum = total;
  *max = m;
}

constexpr int64_t kPixelsPerBlock = 256;

template <typename T>
void pool_channels_last(T* x, Addend<T> add, int64_t channels, int64_t pixels, float* mean,
                        float* max) {
  const int64_t blocks = (pixels + kPixelsPerBlock - 1) / kPixelsPerBlock;
  // Per block: the sums, then the maxima, of every channel.
  std::vector<float> partial(static_cast<size_t>(blocks * 2 * channels));
  at::parallel_for(0, blocks, 1, [&](int64_t begin, int64_t end) {
    for (int64_t b = begin; b < end; ++b) {
      const int64_t first = b * kPixelsPerBlock;
      float* sum = partial.data() + b * 2 * channels;
      float* block_max = sum + channels;
      std::fill(sum, sum + channels, 0.0f);
      std::fill(block_max, block_max + channels, kLowest);
      Addend<T> rows = add;
      if (rows.tensor != nullptr) rows.tensor += first * channels;
      pool_rows(x + first * channels, rows, std::min(kPixelsPerBlock, pixels - first), channels,
                sum, block_max);
    }
  });
  for (int64_t c = 0; c < channels; ++c) {
    double total = 0.0;
    float m = kLowest;
    for (int64_t b = 0; b < blocks; ++b) {
      total += partial[b * 2 * channels + c];
      const float v = partial[b * 2 * channels + channels + c];
      m = v > m ? v : m;
    }
    mean[c] = static_cast<float>(total / static_cast<double>(pixels));
    max[c] = m;
  }
}

template <typename T>
void pool_planes(T* x, Addend<T> add, int64_t channels, int64_t pixels, float* mean,
                 float* max) {
  at::parallel_for(0, channels, 1, [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) {
      double sum = 0.0;
      pool_plane(x + c * pixels, add.tensor != nullptr ? add.tensor + c * pixels : nullptr,
                 add.bias != nullptr ? add.bias[c] : 0.0f, pixels, &sum, max + c);
      mean[c] = static_cast<float>(sum / static_cast<double>(pixels));
    }
  });
}

// The layout the one-pass loops read x (and addend) in, or nothing.
c10::optional<at::MemoryFormat> pass_layout(const torch::Tensor& x, const torch::Tensor* addend) {
  const torch::ScalarType type = x.scalar_type();
  if (!x.is_cpu() || x.dim() != 4 || x.size(0) != 1 || x.numel() == 0 ||
      (type != torch::kFloat32 && type != torch::kBFloat16)) {
    return c10::nullopt;
  }
  // A tensor with size-1 dimensions is dense in both layouts: x's suggestion settles which.
  const at::MemoryFormat format = x.suggest_memory_format();
  if (!x.is_contiguous(format)) return c10::nullopt;
  if (addend != nullptr && (!addend->is_cpu() || addend->scalar_type() != type ||
                            addend->sizes() != x.sizes() || !addend->is_contiguous(format))) {
    return c10::nullopt;
  }
  return format;
}

template <typename T>
torch::Tensor pool(torch::Tensor& x, const torch::Tensor* addend, const torch::Tensor* bias,
                   at::MemoryFormat format) {
  const int64_t channels = x.size(1), pixels = x.size(2) * x.size(3);
  torch::Tensor out = torch::empty({2, channels}, x.options().dtype(torch::kFloat32));
  T* data = reinterpret_cast<T*>(x.data_ptr());
  Addend<T> add;
  if (addend != nullptr) add.tensor = reinterpret_cast<const T*>(addend->data_ptr());
  if (bias != nullptr) add.bias = bias->data_ptr<float>();
  float* mean = out.data_ptr<float>();
  if (format == at::MemoryFormat::ChannelsLast) {
    pool_channels_last(data, add, channels, pixels, mean, mean + channels);
  } else {
    pool_planes(data, add, channels, pixels, mean, mean + channels);
  }
  return out;
}

torch::Tensor one_pass(torch::Tensor& x, const torch::Tensor* addend, const torch::Tensor* bias,
                       at::MemoryFormat format) {
  return x.scalar_type() == torch::kFloat32 ? pool<float>(x, addend, bias, format)
                                            : pool<uint16_t>(x, addend, bias, format);
}

}  // namespace

torch::Tensor channel_statistics(const torch::Tensor& x) {
  if (const auto format = pass_layout(x, nullptr)) {
    torch::Tensor read_only = x;  // the pass without an addend does not write
    return one_pass(read_only, nullptr, nullptr, *format);
  }
  return torch::stack({x.mean({0, 2, 3}), x.amax({0, 2, 3})});
}

torch::Tensor add_and_pool(torch::Tensor& sum, const torch::Tensor& addend) {
  if (const auto format = pass_layout(sum, &addend)) {
    return one_pass(sum, &addend, nullptr, *format);
  }
  sum.add_(addend);
  return channel_statistics(sum);
}

torch::Tensor paired_conv1x1(const torch::Tensor& h, const torch::Tensor& other,
                             const torch::Tensor& weight, const torch::Tensor& bias,
                             torch::Tensor* pooled) {
#if TISTSL_HAVE_ONEDNN
  const int64_t channels = h.dim() == 4 ? h.size(1) : 0;
  const auto format = pass_layout(h, &other);
  if (!format || h.scalar_type() != torch::kFloat32 || at::autocast::is_cpu_enabled() ||
      !weight.is_cpu() || weight.scalar_type() != torch::kFloat32 ||
      weight.sizes() != torch::IntArrayRef({channels, 2 * channels, 1, 1}) ||
      !bias.defined() || !bias.is_cpu() || bias.scalar_type() != torch::kFloat32 ||
      bias.numel() != channels) {
    return {};
  }
  const int64_t pixels = h.size(2) * h.size(3);
  const torch::Tensor w = weight.contiguous();  // row o: the h half, then the other half
  const torch::Tensor b = bias.contiguous();
  torch::Tensor out = torch::empty_like(h, h.options().memory_format(*format));
  const float* weights = w.data_ptr<float>();
  float* result = out.data_ptr<float>();
  const std::pair<const torch::Tensor*, int64_t> halves[] = {{&h, 0}, {&other, channels}};
  for (const auto& [input, offset] : halves) {
    // Each half as the convolution it replaces, for the profiler's arithmetic and shapes.
    RecordedConvolution record(kPairedConv1x1Scope, *input, w.slice(1, offset, offset + channels),
                               offset == 0 ? b : torch::Tensor(), {0, 0}, {1, 1}, {1, 1});
    const float beta = offset == 0 ? 0.0f : 1.0f;
    const float* x = input->data_ptr<float>();
    // Row-major products: channels-last out[P,C] = x[P,C] W_half^T; NCHW out[C,P] = W_half x[C,P].
    const dnnl_status_t status =
        *format == at::MemoryFormat::ChannelsLast
            ? dnnl_sgemm('N', 'T', pixels, channels, channels, 1.0f, x, channels,
                         weights + offset, 2 * channels, beta, result, channels)
            : dnnl_sgemm('N', 'N', channels, pixels, channels, 1.0f, weights + offset,
                         2 * channels, x, pixels, beta, result, pixels);
    if (status != dnnl_success) return {};
    record.set_output(out);
  }
  torch::Tensor statistics = one_pass(out, nullptr, &b, *format);
  if (pooled != nullptr) *pooled = std::move(statistics);
  return out;
#else
  return {};
#endif
}

}  // namespace tistsl::model
