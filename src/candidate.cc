#include "scaratune/candidate.h"

#include <algorithm>

namespace scaratune {

using nlohmann::json;

CandidateTask::CandidateTask(json resolved, std::vector<ParameterOptions> parameters, MetricSet metrics,
                             std::string file)
    : resolved_(std::move(resolved)),
      parameters_(std::move(parameters)),
      metrics_(metrics),
      file_(std::move(file)),
      base_(ParseStudy(resolved_, file_)) {
  base_.source = json();
  // "/controllers/<i>/<rest>" for every parameter: only those controllers change.
  std::vector<TunedController> tuned;
  for (std::size_t k = 0; k < parameters_.size(); ++k) {
    const std::string& path = parameters_[k].path;
    const std::string prefix = "/controllers/";
    const std::size_t slash = path.find('/', prefix.size());
    if (path.rfind(prefix, 0) != 0 || slash == std::string::npos) return;
    const std::string digits = path.substr(prefix.size(), slash - prefix.size());
    if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) return;
    const std::size_t index = std::stoul(digits);
    if (index >= base_.controllers.size()) return;
    auto it = std::find_if(tuned.begin(), tuned.end(), [&](const TunedController& t) { return t.index == index; });
    if (it == tuned.end()) {
      tuned.push_back({index, resolved_.at("controllers").at(index), {}});
      it = tuned.end() - 1;
    }
    it->parameters.emplace_back(k, json::json_pointer(path.substr(slash)));
  }
  tuned_controllers_ = std::move(tuned);
}

std::unique_ptr<CandidateTask> CandidateTask::FromDescription(const json& d) {
  std::vector<ParameterOptions> parameters;
  for (const json& path : d.at("parameters")) {
    ParameterOptions p;
    p.path = path.get<std::string>();
    parameters.push_back(p);
  }
  MetricSet metrics;
  for (const json& name : d.at("metrics")) {
    if (!metrics.Add(name.get<std::string>())) throw std::invalid_argument("unknown metric " + name.dump());
  }
  return std::make_unique<CandidateTask>(d.at("resolved"), std::move(parameters), metrics,
                                         d.at("file").get<std::string>());
}

json CandidateTask::Describe() const {
  json paths = json::array();
  for (const ParameterOptions& p : parameters_) paths.push_back(p.path);
  return {{"kind", "candidate"}, {"resolved", resolved_}, {"parameters", paths}, {"metrics", metrics_.Names()},
          {"file", file_}};
}

Study CandidateTask::CandidateStudy(const std::vector<double>& values) const {
  json doc = resolved_;
  for (std::size_t i = 0; i < values.size(); ++i) doc[json::json_pointer(parameters_[i].path)] = values[i];
  return ParseStudy(doc, file_);
}

Study CandidateTask::RunStudy(const std::vector<double>& values) const {
  if (!tuned_controllers_) return CandidateStudy(values);
  Study candidate = base_;
  for (const TunedController& tuned : *tuned_controllers_) {
    json controller = tuned.resolved;
    for (const auto& [k, pointer] : tuned.parameters) controller[pointer] = values[k];
    candidate.controllers[tuned.index] = ParseController(controller, tuned.index, file_);
  }
  return candidate;
}

void CandidateTask::Run(const std::vector<double>& values, const RunRequest&, RunRecord* out) const {
  Study candidate;
  try {
    candidate = RunStudy(values);
  } catch (const SpecError& e) {
    out->rejection = e.what();
    return;
  }
  SimulateRun(candidate, out, metrics_);
  // The cost needs the metrics, not the dense solution: keep batches small.
  out->result.solution.segments = {};
  out->result.modes = {};
}

}  // namespace scaratune
