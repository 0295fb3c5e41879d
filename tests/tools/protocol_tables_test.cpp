// The paper's table layout: mean over folds, the paper's column order, p-values of the first
// method against the others, and undefined values shown as such.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tools/protocol/paper_tables.h"
#include "tools/protocol/protocol_config.h"
#include "tools/protocol/synthetic_tables.h"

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

// Rows P (one run for both seeds), R1 and R2 in the modes the tables compare, and SGBM.
ProtocolConfig synthetic_config() {
  return parse_protocol_config(
      R"({"protocol": "synthetic", "synthetic": {"source": {"seeds": [1]}, "train": {"seeds": [2]},
          "test": {"seeds": [3]}},
          "training": {"seeds": [0, 1], "common": {"clip": 2}, "stages": [
            {"name": "P", "stage": "pretrain", "steps": 5},
            {"name": "R1", "stage": "i2v", "from": "P", "steps": 2, "no_video": true},
            {"name": "R2", "stage": "i2v", "from": "P", "steps": 2},
            {"name": "R5", "stage": "v2v", "from": "R2", "steps": 3}]},
          "methods": [{"name": "P", "weights": "P", "modes": ["ip", "fvp"]},
                      {"name": "R1", "weights": "R1"},
                      {"name": "R2", "weights": "R2", "modes": ["ip", "fvp", "bidirectional"]},
                      {"name": "R5", "weights": "R5"}, {"name": "SGBM"}]})",
      "synthetic.json");
}

EvaluationResult with_confidence(EvaluationResult r, double auroc, double mean_w) {
  r.has_confidence = true;
  r.confidence.auroc = auroc;
  r.confidence.mean = mean_w;
  r.confidence.low_pct = 5.0;
  r.confidence.error_pct = 20.0;
  return r;
}

// Methods: P ip, P fvp, R1 fvp, R2 ip, R2 fvp, R2 bidirectional, R5 fvp, SGBM fvp; folds seed_0,
// seed_1, two sequences each. R2 fvp is better than R1 and than R2 ip; R5 is slightly worse than
// R2 on one seed only.
SyntheticTables synthetic_tables(const ProtocolConfig& c) {
  SyntheticTableInput input;
  input.config = &c;
  input.folds = {"seed_0", "seed_1"};
  const auto both = [](double a, double b) {
    return std::vector<EvaluationResult>{fold(a, 2), fold(b, 2)};
  };
  input.results = {both(1.9, 1.9), both(1.8, 1.8), both(1.6, 1.7), both(1.5, 1.5),
                   both(1.0, 1.2), both(1.0, 1.2), both(1.0, 1.3), both(3.0, 3.0)};
  input.results[5] = {with_confidence(fold(1.0, 2), 0.75, 0.9),
                      with_confidence(fold(1.2, 2), 0.55, 0.7)};
  input.same_in_every_fold = {true, true, false, false, false, false, false, true};
  input.timings = {{"data/test/seed_3", 1.5, true}, {"train/shared/P", 10.0, false}};
  return make_synthetic_tables(input);
}

TEST(SyntheticTables, SpreadOverSeedsOfEveryRowAndMode) {
  const ProtocolConfig c = synthetic_config();
  ASSERT_EQ(c.methods.size(), 8u);
  const SyntheticTables t = synthetic_tables(c);
  const SyntheticCell& r2 = t.cells[find_method(c, "R2", stages::InferenceMode::kForward)];
  EXPECT_EQ(r2.method, "R2 fvp");
  // Fold summaries (EPE): 1.0 + mean(0, 1) + 0.1 = 1.6 and 1.2 + 0.5 + 0.1 = 1.8.
  ASSERT_EQ(r2.metrics[0].per_seed.size(), 2u);
  EXPECT_NEAR(r2.metrics[0].per_seed[0], 1.6, 1e-12);
  EXPECT_NEAR(r2.metrics[0].mean, 1.7, 1e-12);
  EXPECT_NEAR(r2.metrics[0].std, std::sqrt(0.02), 1e-12);  // sample std of 1.6, 1.8
  EXPECT_NEAR(r2.metrics[0].min, 1.6, 1e-12);
  EXPECT_NEAR(r2.metrics[0].max, 1.8, 1e-12);
  EXPECT_FALSE(r2.has_confidence);
  const SyntheticCell& bidirectional =
      t.cells[find_method(c, "R2", stages::InferenceMode::kBidirectional)];
  ASSERT_TRUE(bidirectional.has_confidence);
  EXPECT_NEAR(bidirectional.confidence[0].mean, 0.65, 1e-12);  // AUROC
  EXPECT_NEAR(bidirectional.confidence[1].min, 0.7, 1e-12);    // mean W
  EXPECT_EQ(t.cells.back().mode, "-");                         // SGBM has no network mode
}

TEST(SyntheticTables, PairedTestsOverSeedsAndSequences) {
  const ProtocolConfig c = synthetic_config();
  const SyntheticTables t = synthetic_tables(c);
  std::vector<std::string> labels;
  for (const SyntheticComparison& k : t.comparisons) labels.push_back(k.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"R2 vs R1", "P: FVP vs IP", "R2: FVP vs IP",
                                              "R5 vs R2"}));  // no R4: no R5 vs R4
  const SyntheticComparison& r2_r1 = t.comparisons[0];
  EXPECT_FALSE(r2_r1.first_fold_only);
  EXPECT_EQ(r2_r1.test.metrics[0].pairs, 4u);  // 2 seeds x 2 sequences
  EXPECT_NEAR(r2_r1.test.metrics[0].mean_a - r2_r1.test.metrics[0].mean_b, -0.65, 1e-12);
  // P's one run serves both seeds: its pairs are counted once.
  EXPECT_TRUE(t.comparisons[1].first_fold_only);
  EXPECT_EQ(t.comparisons[1].test.metrics[0].pairs, 2u);
}

TEST(SyntheticTables, ExpectationsAreDecidedOnTheNumbers) {
  const ProtocolConfig c = synthetic_config();
  const SyntheticTables t = synthetic_tables(c);
  std::map<std::string, std::optional<bool>> holds;
  for (const Expectation& e : t.expectations) holds[e.statement] = e.holds;
  EXPECT_EQ(holds.at("R2 beats R1 in EPE and TEPE (FVP output)"), true);
  EXPECT_EQ(holds.at("R2: FVP beats IP in TEPE"), true);                      // TEPE 0.55 vs 0.75
  EXPECT_EQ(holds.at("P: FVP beats IP in TEPE"), true);                       // 0.9 vs 0.95
  EXPECT_EQ(holds.at("R2: AUROC of 1 - W above 0.7 (error > 1 px)"), false);  // mean 0.65
  // R5 is higher than R2 on seed_1 only: not significantly worse, so no worse.
  EXPECT_EQ(holds.at("R5 (V2V) no worse than R2 (I2V) in EPE and TEPE (FVP output)"), true);
  EXPECT_EQ(holds.at("Every I2V / V2V row trains with the same schedule"), false);  // 2 vs 3 steps
}

TEST(SyntheticTables, MarkdownAndJsonHoldEveryPart) {
  const ProtocolConfig c = synthetic_config();
  const SyntheticTables t = synthetic_tables(c);
  const std::string md = synthetic_markdown(t);
  for (const char* part :
       {"## Table III (FVP output)", "## Every row and mode", "## ST-CFM statistics",
        "## Paired tests", "## Expectations", "## Timings", "| P* | pretrain | init |",
        "| R2 | i2v | P | ✓ | ✓ | ✗ |", "1.70 ± 0.14 [1.60, 1.80]", "- **yes**: R2 beats R1",
        "| train/shared/P | 10.0 | earlier run |"}) {
    EXPECT_NE(md.find(part), std::string::npos) << part << "\n" << md;
  }
  const nlohmann::json j = nlohmann::json::parse(synthetic_json(t));
  EXPECT_EQ(j["folds"], (std::vector<std::string>{"seed_0", "seed_1"}));
  EXPECT_NEAR(j["rows"]["R2"]["fvp"]["EPE_px"]["per_seed"]["seed_1"].get<double>(), 1.8, 1e-12);
  EXPECT_NEAR(j["rows"]["R2"]["fvp"]["per_sequence"]["seed_1/seq1"]["EPE_px"].get<double>(), 2.3,
              1e-12);  // 1.2 + sequence 1 + 0.1
  EXPECT_TRUE(j["rows"]["P"]["ip"]["one_run_for_every_seed"].get<bool>());
  EXPECT_TRUE(j["rows"]["R2"]["ip"]["TEPE_r"]["mean"].is_null());
  for (const char* key : stages::confidence_keys()) {
    EXPECT_TRUE(j["st_cfm"]["R2"].contains(key)) << key;
  }
  EXPECT_EQ(j["stages"]["R5"]["from"], "R2");
  EXPECT_EQ(j["comparisons"][0]["EPE_px"]["pairs"], 4);
  EXPECT_NEAR(j["total_wall_s"].get<double>(), 11.5, 1e-12);
}

}  // namespace
}  // namespace tistsl::tools
