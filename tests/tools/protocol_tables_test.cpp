// The paper's table layout: mean over folds, the paper's column order, p-values of the first
// method against the others, and undefined values shown as such.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tools/protocol/paper_tables.h"

namespace tistsl::tools {
namespace {

using stages::EvaluationResult;
using stages::SequenceMetrics;

// A fold of `sequences` sequences of 3 frames whose EPE is `epe` plus the sequence number.
EvaluationResult fold(double epe, int sequences) {
  std::vector<SequenceMetrics> list;
  for (int s = 0; s < sequences; ++s) {
    SequenceMetrics m;
    m.name = "seq" + std::to_string(s);
    m.frame_count = 3;
    for (int f = 0; f < 3; ++f) {
      stages::FrameErrors e;
      e.epe_px = epe + s + 0.1 * f * (epe > 1.5 ? 2 : 1);
      e.bad3_pct = 10 * e.epe_px;
      e.pixels = 100;
      m.frames.push_back(e);
    }
    m.values.epe_px = (m.frames[0].epe_px + m.frames[1].epe_px + m.frames[2].epe_px) / 3;
    m.values.bad3_pct = 10 * m.values.epe_px;
    m.values.tepe_px = 0.5 * epe;
    list.push_back(m);
  }
  return stages::summarize(list, stages::EvalProtocol::kCodd, false);
}

ProtocolTables two_methods() {
  return make_tables("scared", {"subject_1", "subject_2"}, {"TiS-TSL", "SGBM"},
                     {{fold(1.0, 3), fold(1.2, 3)}, {fold(2.0, 3), fold(2.4, 3)}});
}

TEST(ProtocolTables, MeanOverFoldsAveragesTheFoldSummaries) {
  const ProtocolTables t = two_methods();
  const FoldMean mean = mean_over_folds(t.results[1]);
  // Fold summaries: 2.0 + mean(0, 1, 2) + 0.2 = 3.2 and 2.4 + 1 + 0.2 = 3.6.
  EXPECT_NEAR(mean.values.epe_px, 3.4, 1e-12);
  EXPECT_NEAR(mean.values.tepe_px, 1.1, 1e-12);
  EXPECT_TRUE(std::isnan(mean.values.tepe_r));
  EXPECT_EQ(t.pooled[0].sequences.size(), 6u);
  EXPECT_EQ(t.pooled[0].sequences[3].name, "subject_2/seq0");
}

TEST(ProtocolTables, FirstMethodIsComparedWithEveryOther) {
  const ProtocolTables t = two_methods();
  ASSERT_EQ(t.by_sequences.size(), 1u);
  const stages::MetricComparison& epe = t.by_sequences[0].metrics[0];
  EXPECT_EQ(epe.pairs, 6u);
  ASSERT_TRUE(epe.t_test.has_value());
  EXPECT_LT(epe.t_test->p_value, 1e-4);  // SGBM is 1.1 to 1.3 px worse on every sequence
  EXPECT_EQ(t.by_frames[0].metrics[0].pairs, 18u);
}

TEST(ProtocolTables, MarkdownFollowsThePaperColumnOrder) {
  const std::string md = tables_markdown(two_methods());
  const std::size_t tepe = md.find("TEPE (px)"), epe = md.find("| EPE (px)");
  ASSERT_NE(tepe, std::string::npos);
  ASSERT_NE(epe, std::string::npos);
  EXPECT_LT(tepe, epe);
  EXPECT_NE(md.find("## Mean over 2 folds"), std::string::npos);
  EXPECT_NE(md.find("## Fold subject_2"), std::string::npos);
  EXPECT_NE(md.find("| SGBM | 1.10 | - | - | - | 3.40 | 34.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| SGBM | sequences |"), std::string::npos);
  EXPECT_EQ(md.find("depth MAE"), std::string::npos);  // no fold evaluated depth
}

TEST(ProtocolTables, JsonHoldsFoldsMeansAndPValues) {
  const nlohmann::json j = nlohmann::json::parse(tables_json(two_methods()));
  EXPECT_EQ(j["columns"][0], "TEPE_px");
  EXPECT_NEAR(j["folds"]["subject_1"]["SGBM"]["EPE_px"].get<double>(), 3.2, 1e-12);
  EXPECT_NEAR(j["mean_over_folds"]["TiS-TSL"]["EPE_px"].get<double>(), 2.2, 1e-12);
  EXPECT_TRUE(j["mean_over_folds"]["TiS-TSL"]["TEPE_r"].is_null());
  const auto& p = j["significance"]["against"]["SGBM"]["sequences"]["EPE_px"];
  EXPECT_LT(p["t_p"].get<double>(), 1e-4);
  EXPECT_LT(p["wilcoxon_p"].get<double>(), 0.05);
  EXPECT_EQ(j["significance"]["reference"], "TiS-TSL");
}

TEST(ProtocolTables, MismatchedSequencesAreRejected) {
  EXPECT_THROW(make_tables("scared", {"subject_1"}, {"a", "b"}, {{fold(1.0, 3)}, {fold(1.0, 2)}}),
               std::invalid_argument);
  EXPECT_THROW(make_tables("scared", {"subject_1"}, {"a", "b"}, {{fold(1.0, 3)}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace tistsl::tools
