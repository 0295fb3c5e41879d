#include "model/options.h"

#include <cmath>
#include <stdexcept>

namespace tistsl::model {

TisOptions TisOptions::official() { return TisOptions{}; }

TisOptions TisOptions::small() {
  TisOptions options;
  options.hidden_dims = {64, 64, 64};
  return options;
}

TisOptions TisOptions::preset(const std::string& name) {
  if (name == "official") return official();
  if (name == "small") return small();
  throw std::invalid_argument("unknown model preset '" + name + "' (known: official, small)");
}

void TisOptions::validate() const {
  if (n_gru_layers < 1 || n_gru_layers > 3) {
    throw std::invalid_argument("n_gru_layers must be 1, 2 or 3, got " +
                                std::to_string(n_gru_layers));
  }
  if (hidden_dims.size() != 3) {
    throw std::invalid_argument("hidden_dims must have 3 entries (1/16, 1/8, 1/4), got " +
                                std::to_string(hidden_dims.size()));
  }
  for (const int64_t dim : hidden_dims) {
    if (dim < 1) {
      throw std::invalid_argument("hidden_dims entries must be >= 1, got " + std::to_string(dim));
    }
  }
  // The 3D hourglass halves the disparity axis three times and concatenates skips unresized.
  if (max_disp <= 0 || max_disp % 32 != 0) {
    throw std::invalid_argument("max_disp must be a positive multiple of 32, got " +
                                std::to_string(max_disp));
  }
  if (corr_levels < 1 || corr_radius < 1) {
    throw std::invalid_argument("corr_levels and corr_radius must be >= 1, got " +
                                std::to_string(corr_levels) + " and " +
                                std::to_string(corr_radius));
  }
  if (!(warm_start >= 0.0 && warm_start <= 1.0)) {
    throw std::invalid_argument("warm_start must be in [0, 1], got " + std::to_string(warm_start));
  }
  if (!(temporal_filter >= 0.0 && temporal_filter <= 1.0)) {
    throw std::invalid_argument("temporal_filter must be in [0, 1], got " +
                                std::to_string(temporal_filter));
  }
  if (!(temporal_filter_px > 0.0 && std::isfinite(temporal_filter_px))) {
    throw std::invalid_argument("temporal_filter_px must be a positive number of pixels, got " +
                                std::to_string(temporal_filter_px));
  }
  if (fusion_reduction < 1) {
    throw std::invalid_argument("fusion_reduction must be >= 1, got " +
                                std::to_string(fusion_reduction));
  }
}

}  // namespace tistsl::model
