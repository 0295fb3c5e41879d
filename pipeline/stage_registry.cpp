#include "pipeline/stage_registry.h"

namespace tistsl::pipeline {

namespace {

template <typename Table>
const auto& find(const Table& table, stages::StageKind kind, const std::string& name) {
  const auto it = table.find(name);
  if (it != table.end()) return it->second.factory;
  std::string known;
  for (const auto& [key, entry] : table) known += (known.empty() ? "" : ", ") + key;
  const std::string singular = stages::kind_name(kind);
  const std::string plural = singular + (singular.back() == 's' ? "es" : "s");
  throw std::invalid_argument("unknown " + singular + " '" + name + "': registered " + plural +
                              " are " + (known.empty() ? "none" : known) +
                              " (see `tistsl stages`)");
}

template <typename Table>
void append(const Table& table, std::vector<StageInfo>& out) {
  for (const auto& [name, entry] : table) out.push_back(entry.info);
}

}  // namespace

stages::SequencePtr StageRegistry::create_source(const std::string& name, const std::string& input,
                                                 const stages::StageOptions& options) const {
  return find(sources_, stages::StageKind::kSource, name)(input, options);
}

std::unique_ptr<stages::FrameTransformStage> StageRegistry::create_transform(
    const std::string& name, const stages::StageOptions& options) const {
  return find(transforms_, stages::StageKind::kFrameTransform, name)(options);
}

std::unique_ptr<stages::MatcherStage> StageRegistry::create_matcher(
    const std::string& name, const stages::StageOptions& options) const {
  return find(matchers_, stages::StageKind::kMatcher, name)(options);
}

std::unique_ptr<stages::PostProcessStage> StageRegistry::create_post_process(
    const std::string& name, const stages::StageOptions& options) const {
  return find(post_, stages::StageKind::kPostProcess, name)(options);
}

std::unique_ptr<stages::SinkStage> StageRegistry::create_sink(
    const std::string& name, const stages::StageOptions& options) const {
  return find(sinks_, stages::StageKind::kSink, name)(options);
}

bool StageRegistry::contains(stages::StageKind kind, const std::string& name) const {
  switch (kind) {
    case stages::StageKind::kSource:
      return sources_.count(name) > 0;
    case stages::StageKind::kFrameTransform:
      return transforms_.count(name) > 0;
    case stages::StageKind::kMatcher:
      return matchers_.count(name) > 0;
    case stages::StageKind::kPostProcess:
      return post_.count(name) > 0;
    case stages::StageKind::kSink:
      return sinks_.count(name) > 0;
  }
  return false;
}

std::vector<StageInfo> StageRegistry::list() const {
  std::vector<StageInfo> out;
  append(sources_, out);
  append(transforms_, out);
  append(matchers_, out);
  append(post_, out);
  append(sinks_, out);
  return out;
}

}  // namespace tistsl::pipeline
