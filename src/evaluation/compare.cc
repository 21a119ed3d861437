#include "scaratune/evaluation/compare.h"

#include <nlohmann/json.hpp>

#include "scaratune/core/spec_error.h"

namespace scaratune {

using nlohmann::json;

namespace {

std::vector<std::pair<std::size_t, std::size_t>> MatchRuns(const Study& a, const Study& b,
                                                           const std::vector<RunRecord>& ra,
                                                           const std::vector<RunRecord>& rb) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    const RunRecord& x = ra[i];
    const std::string& sname = a.scenarios[x.scenario].name;
    const std::string& cname = a.controllers[x.controller].name;
    std::optional<std::size_t> by_name, by_index;
    for (std::size_t k = 0; k < rb.size(); ++k) {
      const RunRecord& y = rb[k];
      if (b.scenarios[y.scenario].name != sname) continue;
      if (b.controllers[y.controller].name == cname) by_name = k;
      if (y.controller == x.controller) by_index = k;
    }
    if (by_name || by_index) pairs.emplace_back(i, by_name ? *by_name : *by_index);
  }
  return pairs;
}

}  // namespace

ComparedRuns CompareRuns(const Study& a, const Study& b) {
  // Checked before simulating: runs pair up only where a scenario name is shared.
  const auto names = [](const Study& s) {
    json list = json::array();
    for (const ScenarioOptions& sc : s.scenarios) list.push_back(sc.name);
    return list;
  };
  bool shared = false;
  for (const ScenarioOptions& sa : a.scenarios) {
    for (const ScenarioOptions& sb : b.scenarios) shared = shared || sa.name == sb.name;
  }
  if (!shared) {
    throw SpecError(b.file, "/scenarios",
                    "shares no scenario name with " + a.file + ": expected one of " + names(a).dump() + ", got " +
                        names(b).dump());
  }
  ComparedRuns out;
  out.a = SimulateStudy(a);
  out.b = SimulateStudy(b);
  out.pairs = MatchRuns(a, b, out.a, out.b);
  // Each side's own tuning cost (by the code tune uses), where it has a tuning block.
  if (a.tuning) out.cost_a = SpecCost(a, out.a);
  if (b.tuning) out.cost_b = SpecCost(b, out.b);
  return out;
}

}  // namespace scaratune
