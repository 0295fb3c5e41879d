#include "tools/protocol/synthetic_config.h"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <utility>

#include "stages/synth/synth_domain.h"

namespace tistsl::tools {

namespace {

[[noreturn]] void fail(const ProtocolConfig& c, const std::string& key, const std::string& rule) {
  throw std::runtime_error("config '" + c.source + "': key '" + key + "' " + rule);
}

void read_split(const ConfigReader& r, SyntheticSplit& split) {
  r.only({"domain", "frames", "seeds"});
  r.get("domain", split.domain);
  const std::vector<std::string> domains = stages::synth_domain_names();
  if (std::find(domains.begin(), domains.end(), split.domain) == domains.end()) {
    r.fail("domain", "must be source or target, got '" + split.domain + "'");
  }
  r.get_int("frames", split.frames, 1);
  r.get_seeds("seeds", split.seeds);
}

std::string flags_text(const stages::TrainConfig& t) {
  return t.stage + " with no_video " + (t.no_video ? "true" : "false") + ", no_fvp " +
         (t.no_fvp ? "true" : "false") + ", no_stcfm " + (t.no_stcfm ? "true" : "false");
}

bool trains_as(const TableThreeRow& row, const stages::TrainConfig& t) {
  // no_fvp only changes a clip term, so it is false wherever the row trains without video.
  return t.stage == row.stage && t.no_video == (row.stage == "i2v" && !row.video) &&
         t.no_fvp == (row.video && !row.fvp) && t.no_stcfm == (row.stage == "v2v" && !row.stcfm);
}

// Methods named after a Table III row train as that row, so the table cannot mislabel a run.
void check_rows(const ProtocolConfig& c) {
  for (const ProtocolMethod& m : c.methods) {
    const TableThreeRow* row = find_table_three_row(m.row);
    const ProtocolStage* stage = m.matcher.network() ? find_stage(c, m.weights) : nullptr;
    if (row == nullptr || stage == nullptr || trains_as(*row, stage->train)) continue;
    fail(c, "methods[" + std::to_string(m.entry) + "].weights",
         "gives row '" + row->name + "' (Table III: " + row->description + ") the stage '" +
             stage->name + "', which is " + flags_text(stage->train));
  }
}

void check_seeds(const ProtocolConfig& c) {
  for (const std::string& name : synthetic_split_names()) {
    std::set<uint64_t> seen;
    for (uint64_t seed : synthetic_split(c.synthetic, name).seeds) {
      if (!seen.insert(seed).second) {
        fail(c, "synthetic." + name + ".seeds", "repeats seed " + std::to_string(seed));
      }
    }
  }
  if (c.synthetic.train.seeds.empty()) {
    fail(c, "synthetic.train.seeds", "must list at least one seed (a target training video each)");
  }
  if (c.synthetic.test.seeds.empty()) {
    fail(c, "synthetic.test.seeds", "must list at least one seed (a held-out video each)");
  }
  for (const char* other : {"train", "source"}) {
    const std::vector<uint64_t>& seeds = synthetic_split(c.synthetic, other).seeds;
    for (uint64_t seed : c.synthetic.test.seeds) {
      if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end()) {
        fail(c, "synthetic.test.seeds",
             "holds seed " + std::to_string(seed) + ", which synthetic." + other +
                 ".seeds also holds (held-out videos must not be trained on)");
      }
    }
  }
}

void check_videos(const ProtocolConfig& c) {
  for (const std::string& name : synthetic_split_names()) {
    try {
      stages::validate_synth_options(synthetic_video_options(c.synthetic, name, 0));
    } catch (const std::invalid_argument& error) {
      fail(c, "synthetic",
           std::string("gives the generator bad ") + name + " videos: " + error.what());
    }
  }
  for (const ProtocolStage& stage : c.training.stages) {
    const bool source = stage.shared && stage.train.data.empty();
    if (source && c.synthetic.source.seeds.empty() && given_weights(c, "all", stage.name).empty()) {
      fail(c, "synthetic.source.seeds",
           "is empty, but stage '" + stage.name + "' trains on the source videos");
    }
    const bool clips =
        stage.train.stage == "v2v" || (stage.train.stage == "i2v" && !stage.train.no_video);
    if (!source && clips && c.synthetic.train.frames < stage.train.clip) {
      fail(c, "synthetic.train.frames",
           "is " + std::to_string(c.synthetic.train.frames) + ", fewer than the " +
               std::to_string(stage.train.clip) + "-frame clips of stage '" + stage.name + "'");
    }
  }
  if (c.synthetic.test.frames < 2) {
    fail(c, "synthetic.test.frames", "must be >= 2 (TEPE compares consecutive frames)");
  }
}

}  // namespace

const std::vector<TableThreeRow>& table_three_rows() {
  static const std::vector<TableThreeRow> rows = {
      {"P", "pretrain", false, false, false, "supervised pretraining on the source domain"},
      {"R1", "i2v", false, false, false, "I2V on the keyframe labels only (no video)"},
      {"R2", "i2v", true, true, false, "I2V with video, student in FVP mode"},
      {"R3", "i2v", true, false, false, "I2V with video, student in IP mode (no FVP)"},
      {"R4", "v2v", true, true, false, "V2V without ST-CFM (W = 1)"},
      {"R5", "v2v", true, true, true, "V2V with ST-CFM"}};
  return rows;
}

const TableThreeRow* find_table_three_row(const std::string& name) {
  for (const TableThreeRow& row : table_three_rows()) {
    if (row.name == name) return &row;
  }
  return nullptr;
}

const std::vector<std::string>& synthetic_split_names() {
  static const std::vector<std::string> names = {"source", "train", "test"};
  return names;
}

const SyntheticSplit& synthetic_split(const ProtocolSynthetic& synthetic, const std::string& name) {
  if (name == "source") return synthetic.source;
  if (name == "train") return synthetic.train;
  if (name == "test") return synthetic.test;
  throw std::invalid_argument("synthetic split must be source, train or test, got '" + name + "'");
}

stages::SynthOptions synthetic_video_options(const ProtocolSynthetic& synthetic,
                                             const std::string& name, uint64_t seed) {
  const SyntheticSplit& split = synthetic_split(synthetic, name);
  stages::SynthOptions options = stages::apply_synth_domain(split.domain);
  options.width = synthetic.width;
  options.height = synthetic.height;
  options.frames = split.frames;
  options.seed = seed;
  options.label_first = name == "train";  // one keyframe label per video, as SCARED has
  return options;
}

ProtocolSynthetic read_synthetic(const ConfigReader& r) {
  r.only({"width", "height", "source", "train", "test"});
  ProtocolSynthetic synthetic;
  r.get_int("width", synthetic.width, 16);
  r.get_int("height", synthetic.height, 16);
  const std::pair<const char*, SyntheticSplit*> splits[] = {
      {"source", &synthetic.source}, {"train", &synthetic.train}, {"test", &synthetic.test}};
  for (const auto& [name, split] : splits) {
    if (r.has(name)) read_split(r.object(name), *split);
  }
  return synthetic;
}

void validate_synthetic(const ProtocolConfig& c) {
  check_seeds(c);
  check_videos(c);
  check_rows(c);
}

}  // namespace tistsl::tools
