// Architecture options of the time-switchable IGEV-Stereo network.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tistsl::model {

// One typed struct replaces the official `args` bag. Defaults are the official IGEV-Stereo ones,
// so `TisOptions{}` loads the released checkpoints.
struct TisOptions {
  // GRU hidden channels in the official order: index 0 = 1/16, 1 = 1/8, 2 = 1/4 resolution.
  std::vector<int64_t> hidden_dims{128, 128, 128};
  int64_t n_gru_layers = 3;  // GRU levels, 1..3 (3 = 1/4, 1/8 and 1/16)
  int64_t corr_levels = 2;   // pyramid levels of the geometry encoding volume lookup
  int64_t corr_radius = 4;   // lookup taps are -r..r around the current disparity (bins at 1/4)
  int64_t max_disp = 192;    // full-resolution pixels; the volume has max_disp / 4 bins
  int64_t fusion_reduction = 16;  // CBAM channel-attention MLP reduction of the temporal fusion
  // Not in the paper (data/weights/README.md, "Fourth pilot"): in FVP and BVP, each frame starts
  // its iterations from (1 - w) * its own initial disparity + w * the neighbour's final one, at
  // 1/4 resolution. 0 (the default) is the paper's model; no parameters depend on it.
  double warm_start = 0.0;
  // Not in the paper (data/weights/README.md, "Fifth pilot"): in FVP and BVP, each output
  // disparity d is blended per pixel with the neighbour frame's filtered final output p,
  //   d' = d + g (p - d),   g = temporal_filter * exp(-((p - d) / temporal_filter_px)^2 / 2):
  // a temporal filter that steadies what agrees with the previous frame and leaves alone what
  // moved. It has no parameters and does not feed back into the iterations. 0 = the paper.
  double temporal_filter = 0.0;
  double temporal_filter_px = 1.0;  // full-resolution pixels

  // The official architecture (12,598,114 IGEV parameters).
  static TisOptions official();
  // A small network for CPU tests and demos: narrower GRUs, same topology.
  static TisOptions small();
  // By name: "official" or "small"; throws std::invalid_argument naming the known presets.
  static TisOptions preset(const std::string& name);

  // Throws std::invalid_argument with the rule when the options cannot build a network.
  void validate() const;
  // Channels of the 1/4 geometry feature fed to the motion encoder: levels * (2r+1) * (8+1).
  int64_t geo_channels() const { return corr_levels * (2 * corr_radius + 1) * (8 + 1); }
  int64_t disparity_bins() const { return max_disp / 4; }
};

}  // namespace tistsl::model
