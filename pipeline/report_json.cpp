#include "pipeline/report_json.h"

namespace tistsl::pipeline {

nlohmann::json report_json(const RunReport& report) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageTiming& t : report.stages) {
    if (t.seconds.empty()) continue;
    stages.push_back({{"name", t.name},
                      {"kind", t.kind},
                      {"calls", t.seconds.size()},
                      {"median_s", t.median()},
                      {"p90_s", t.p90()},
                      {"total_s", t.total()}});
  }
  return {{"frames", report.frames},
          {"seconds", report.seconds},
          {"fps", report.fps()},
          {"max_in_flight", report.max_in_flight},
          {"stages", stages}};
}

nlohmann::json geometry_json(const std::optional<stages::StereoGeometry>& geometry) {
  if (!geometry) return nullptr;
  nlohmann::json q = nlohmann::json::array();
  cv::Mat q64;
  if (!geometry->Q.empty()) geometry->Q.convertTo(q64, CV_64F);
  for (int r = 0; r < q64.rows; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < q64.cols; ++c) row.push_back(q64.at<double>(r, c));
    q.push_back(row);
  }
  // The rectified camera matrix: Q(0,3) = -cx, Q(1,3) = -cy, Q(2,3) = f (cv::stereoRectify).
  nlohmann::json k = nullptr;
  if (q64.rows == 4 && q64.cols == 4) {
    const double f = geometry->focal_px, cx = -q64.at<double>(0, 3), cy = -q64.at<double>(1, 3);
    k = {{f, 0.0, cx}, {0.0, f, cy}, {0.0, 0.0, 1.0}};
  }
  return {{"focal_px", geometry->focal_px},
          {"baseline", geometry->baseline},
          {"units", geometry->units},
          {"K", k},
          {"Q", q}};
}

}  // namespace tistsl::pipeline
