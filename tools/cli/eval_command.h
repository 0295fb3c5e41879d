// `tistsl eval`: the metrics of predicted disparity sequences against ground truth (CODD protocol
// by default, or DynamicStereo's), optionally SCARED depth MAE, a paired comparison with a second
// method, and a self-contained HTML report with temporal profiles, error maps and TEPE curves.
//
//   tistsl eval --pred DIR --gt DIR [--flow DIR] [--protocol codd|dynamicstereo] [--json FILE]
//               [--csv FILE] [--report FILE] [--calibration FILE] [--left DIR] [--compare DIR2]
//               [--confidence DIR]
//
// DIR holds one folder per sequence (or one sequence's frames directly), frames in natural order:
// disparity as PFM, PNG16 (/256) or float TIFF; flow as .flo (file N = flow from frame N to N+1);
// left images as PNG/JPEG; confidence W in [0, 1] as 8- or 16-bit PNG or PFM, matched to the
// predictions by file name (`tistsl infer --mode bidirectional`'s confidence/ as it is).
// --calibration is a SCARED reprojection JSON (`reprojection-matrix`) or an OpenCV calibration
// YAML/XML (M1|K1 D1 M2|K2 D2 R T; rectified with cv::stereoRectify when not already
// rectified). --confidence adds confidence_auroc (1 - W against error > 1 px), confidence_mean,
// confidence_low_pct (W < 0.5) and error_gt1px_pct over the protocol's valid pixels. Outputs are
// written atomically; errors are one line.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace tistsl::tools {

struct EvalOptions {
  std::string pred;                      // predicted disparity folder
  std::string gt;                        // ground-truth disparity folder
  std::string flow;                      // optional forward-flow folder (CODD; none = zero flow)
  std::string protocol = "codd";         // codd | dynamicstereo
  std::string json;                      // optional metrics JSON
  std::string csv;                       // optional metrics CSV (one row per sequence + summary)
  std::string report;                    // optional report.html
  std::string calibration;               // optional: enables depth MAE (mm)
  std::string left;                      // optional left images for the profile pictures
  std::string compare;                   // optional second prediction folder for paired tests
  std::string confidence;                // optional confidence folder: adds the confidence keys
  std::string name = "pred";             // method name of --pred in tables and the report
  std::string compare_name = "compare";  // method name of --compare
  std::string compare_over = "frames";   // paired tests over frames | sequences
  int profile_row = -1;                  // image row of the temporal profiles (-1 = middle)
  int profile_column = -1;               // image column instead of a row (-1 = use a row)
};

// Registers the subcommand on `app`; its callback runs run_eval.
void add_eval_command(CLI::App& app);

// Prints the table and writes the requested files. Throws std::exception with one line naming the
// input and the rule on any failure; leaves no partial output file under its final name.
void run_eval(const EvalOptions& options);

}  // namespace tistsl::tools
