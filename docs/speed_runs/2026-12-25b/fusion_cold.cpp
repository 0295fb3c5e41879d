// The temporal fusion alone, as FVP runs it: one frame's 12 iterations x 3 levels (1/4, 1/8, 1/16
// of 256x320), each neighbour state last touched a frame ago (cold, 16 MB of other writes between
// iterations) and h just written (hot). Prints the median over 40 frames of the fusion's time.
// Variant 0: forward(h, other), the neighbour pooled again; 1: forward(h, other, kept, &pooled),
// the neighbour's statistics kept from its own frame, the result's handed on. Not part of the
// build; from the repository root, after cmake --build build:
//   c++ -O3 -DNDEBUG -std=c++17 -D_GLIBCXX_USE_CXX11_ABI=1 -I. -Ibuild/model/generated \
//     -isystem /usr/include/torch/csrc/api/include docs/speed_runs/2026-12-25b/fusion_cold.cpp \
//     build/model/libtistsl_model.a /usr/lib/x86_64-linux-gnu/libtorch_cpu.so \
//     /usr/lib/x86_64-linux-gnu/libtorch.so /usr/lib/x86_64-linux-gnu/libc10.so \
//     /usr/lib/x86_64-linux-gnu/libdnnl.so -lpthread -o /tmp/fusion_cold
//   /tmp/fusion_cold 128 1     # channels (official 128, small 64), variant
// (Build with -DBEFORE_KEPT_STATISTICS against a library from before 2026-12-25b: variant 0 only.)
#include <malloc.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "model/temporal_fusion.h"

using tistsl::model::TemporalFusion;

int main(int argc, char** argv) {
  // A steady allocator, as in the network, where freed blocks are reused: a fresh mmap per call
  // made page faults most of this loop's time on this VM.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  torch::set_num_threads(2);
  const int64_t channels = argc > 1 ? std::atoi(argv[1]) : 128;
  const int variant = argc > 2 ? std::atoi(argv[2]) : 0;
  const int64_t sizes[3][2] = {{64, 80}, {32, 40}, {16, 20}};
  const auto layout = torch::MemoryFormat::ChannelsLast;
  torch::manual_seed(1);
  std::vector<TemporalFusion> fusions;
  std::vector<torch::Tensor> hs;
  std::vector<std::vector<torch::Tensor>> others(3), kept(3);
  for (int k = 0; k < 3; ++k) {
    fusions.emplace_back(channels, 16);
    torch::NoGradGuard no_grad;
    for (auto& p : fusions.back()->parameters()) p.normal_(0.0, 0.1);
    hs.push_back(torch::randn({1, channels, sizes[k][0], sizes[k][1]}).contiguous(layout));
    for (int i = 0; i < 12; ++i) {
      others[k].push_back(torch::randn({1, channels, sizes[k][0], sizes[k][1]}).contiguous(layout));
      const torch::Tensor& x = others[k].back();
      kept[k].push_back(torch::stack({x.mean({0, 2, 3}), x.amax({0, 2, 3})}));
    }
  }
  torch::Tensor traffic = torch::zeros({int64_t{16} << 20});  // 64 MB, a quarter per iteration
  torch::NoGradGuard no_grad;
  std::vector<double> frames;
  for (int frame = 0; frame < 40; ++frame) {
    double total = 0;
    for (int i = 0; i < 12; ++i) {
      traffic.slice(0, (i % 4) << 22, ((i % 4) + 1) << 22).add_(1.0);
      for (int k = 0; k < 3; ++k) {
        hs[k].mul_(1.0);
        const auto start = std::chrono::steady_clock::now();
#ifdef BEFORE_KEPT_STATISTICS
        fusions[k]->forward(hs[k], others[k][i]);
#else
        torch::Tensor pooled;
        if (variant == 0) {
          fusions[k]->forward(hs[k], others[k][i]);
        } else {
          fusions[k]->forward(hs[k], others[k][i], kept[k][i], &pooled);
        }
#endif
        total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                           start)
                     .count();
      }
    }
    frames.push_back(total);
  }
  std::sort(frames.begin(), frames.end());
  std::printf("channels %ld, variant %d: the fusion %.2f ms a frame (%.3f an iteration)\n",
              channels, variant, frames[frames.size() / 2], frames[frames.size() / 2] / 12);
}
