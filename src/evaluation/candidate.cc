#include "scaratune/evaluation/candidate.h"

#include <algorithm>
#include <stdexcept>

namespace scaratune {

using nlohmann::json;

CandidateTask::CandidateTask(json resolved, std::vector<ParameterOptions> parameters, MetricSet metrics,
                             std::string file, std::optional<UncertaintyOptions> uncertainty)
    : resolved_(std::move(resolved)),
      parameters_(std::move(parameters)),
      metrics_(metrics),
      file_(std::move(file)),
      base_(ParseStudy(resolved_, file_)),
      uncertainty_(std::move(uncertainty)) {
  base_.source = json();
  if (uncertainty_) {
    Study with = base_;
    with.uncertainty = uncertainty_;
    samples_ = std::make_shared<const SampleSet>(with);
    auto sampled = std::make_shared<SampledStudies>();
    sampled->studies.resize(samples_->size());
    sampled->rejections.resize(samples_->size());
    for (std::size_t i = 0; i < samples_->size(); ++i) {
      try {
        sampled->studies[i] = samples_->SampleStudy(i, resolved_, file_);
        sampled->studies[i]->source = json();
      } catch (const SpecError& e) {
        sampled->rejections[i] = e.what();
      }
    }
    sampled_ = std::move(sampled);
  }
  // "/controllers/<i>/<rest>" for every parameter: only those controllers change.
  std::vector<TunedController> tuned;
  for (std::size_t k = 0; k < parameters_.size(); ++k) {
    const auto controller = ControllerPointer(parameters_[k].path, base_.controllers.size());
    if (!controller) return;
    const std::size_t index = controller->first;
    auto it = std::find_if(tuned.begin(), tuned.end(), [&](const TunedController& t) { return t.index == index; });
    if (it == tuned.end()) {
      tuned.push_back({index, resolved_.at("controllers").at(index), {}});
      it = tuned.end() - 1;
    }
    it->parameters.emplace_back(k, json::json_pointer(controller->second));
  }
  tuned_controllers_ = std::move(tuned);
  scratch_->free.resize(tuned_controllers_->size());
}

CandidateTask::CandidateTask(const CandidateTask& other, MetricSet metrics) : CandidateTask(other) {
  metrics_ = metrics;
}

namespace {
// RebuildRunTask's factory for {"kind": "candidate"} (executor.h).
const RunTaskKind kCandidateTaskKind("candidate", [](const nlohmann::json& d) -> std::unique_ptr<RunTask> {
  return CandidateTask::FromDescription(d);
});
}  // namespace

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
  std::optional<UncertaintyOptions> uncertainty;
  if (d.contains("uncertainty")) {
    json doc = d.at("resolved");
    doc["uncertainty"] = d.at("uncertainty");
    uncertainty = ParseStudy(doc, d.at("file").get<std::string>()).uncertainty;
  }
  return std::make_unique<CandidateTask>(d.at("resolved"), std::move(parameters), metrics,
                                         d.at("file").get<std::string>(), std::move(uncertainty));
}

json CandidateTask::Describe() const {
  json paths = json::array();
  for (const ParameterOptions& p : parameters_) paths.push_back(p.path);
  json d = {{"kind", "candidate"}, {"resolved", resolved_}, {"parameters", paths}, {"metrics", metrics_.Names()},
            {"file", file_}};
  if (uncertainty_) d["uncertainty"] = ToJson(*uncertainty_);
  return d;
}

json CandidateTask::CandidateDocument(const std::vector<double>& values) const {
  json doc = resolved_;
  for (std::size_t i = 0; i < values.size(); ++i) doc[json::json_pointer(parameters_[i].path)] = values[i];
  return doc;
}

Study CandidateTask::CandidateStudy(const std::vector<double>& values) const {
  return ParseStudy(CandidateDocument(values), file_);
}

void CandidateTask::SetTunedControllers(const std::vector<double>& values, std::vector<ControllerSpec>* controllers) const {
  const std::vector<TunedController>& tuned = *tuned_controllers_;
  for (std::size_t t = 0; t < tuned.size(); ++t) {
    std::unique_ptr<json> controller;
    {
      const std::lock_guard<std::mutex> lock(scratch_->mutex);
      if (!scratch_->free[t].empty()) {
        controller = std::move(scratch_->free[t].back());
        scratch_->free[t].pop_back();
      }
    }
    if (!controller) controller = std::make_unique<json>(tuned[t].resolved);
    for (const auto& [k, pointer] : tuned[t].parameters) (*controller)[pointer] = values[k];
    const auto give_back = [&] {
      const std::lock_guard<std::mutex> lock(scratch_->mutex);
      scratch_->free[t].push_back(std::move(controller));
    };
    try {
      (*controllers)[tuned[t].index] = ParseController(*controller, tuned[t].index, file_);
    } catch (...) {  // a rejected candidate: the document is still whole
      give_back();
      throw;
    }
    give_back();
  }
}

Study CandidateTask::RunStudy(const std::vector<double>& values) const {
  if (!tuned_controllers_) return CandidateStudy(values);
  Study candidate = base_;
  SetTunedControllers(values, &candidate.controllers);
  return candidate;
}

bool CandidateTask::SampleRunStudy(const std::vector<double>& values, std::size_t i, Study* study,
                                   RunRecord* out) const {
  if (!sampled_ || i >= sampled_->studies.size()) {
    throw std::out_of_range("candidate task: no uncertainty sample " + std::to_string(i));
  }
  if (tuned_controllers_) {
    // Samples never touch controllers (spec rule), so the candidate's gains are checked once, on their own.
    std::vector<ControllerSpec> controllers = base_.controllers;
    try {
      SetTunedControllers(values, &controllers);
    } catch (const SpecError& e) {
      out->rejection = e.what();
      return false;
    }
    if (!sampled_->studies[i]) {
      out->rejection = sampled_->rejections[i];
      out->sample_rejected = true;
      return false;
    }
    *study = *sampled_->studies[i];
    study->controllers = std::move(controllers);
    return true;
  }
  const json doc = CandidateDocument(values);
  try {
    ParseStudy(doc, file_);
  } catch (const SpecError& e) {
    out->rejection = e.what();
    return false;
  }
  try {
    *study = samples_->SampleStudy(i, doc, file_);
  } catch (const SpecError& e) {
    out->rejection = e.what();
    out->sample_rejected = true;
    return false;
  }
  return true;
}

void CandidateTask::Run(const std::vector<double>& values, const RunRequest& request, RunRecord* out) const {
  Study candidate;
  if (request.sample >= 0) {
    if (!SampleRunStudy(values, static_cast<std::size_t>(request.sample), &candidate, out)) return;
  } else {
    try {
      candidate = RunStudy(values);
    } catch (const SpecError& e) {
      out->rejection = e.what();
      return;
    }
  }
  SimulateRun(candidate, out, metrics_);
  // The cost needs the metrics, not the dense solution: keep batches small.
  out->result.solution.segments = {};
  out->result.modes = {};
}

}  // namespace scaratune
