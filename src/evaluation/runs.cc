#include "scaratune/evaluation/runs.h"

#include <exception>
#include <string>

#include <omp.h>

namespace scaratune {

void SimulateRun(const Study& study, RunRecord* run, const MetricSet& wanted) {
  const ScenarioOptions& scenario = study.scenarios[run->scenario];
  const ControllerParams<double>& controller = study.controllers[run->controller].params;
  try {
    run->result = Simulate<double>(study.controller_model, controller, scenario, study.simulation);
    if (run->result.status == SolverStatus::kOk) {
      const ClosedLoop<double> loop(study.controller_model, controller, scenario);
      run->metrics = ComputeMetrics(loop, run->result, study.metrics, wanted);
    }
  } catch (const std::exception& e) {  // never let an exception leave a parallel region
    run->result.status = SolverStatus::kInternalError;
    run->result.message = std::string("internal error: ") + e.what();
    run->metrics.reset();
  }
}

std::vector<RunRecord> SimulateStudy(const Study& study, int threads) {
  std::vector<RunRecord> runs;
  for (std::size_t s = 0; s < study.scenarios.size(); ++s) {
    for (std::size_t c = 0; c < study.controllers.size(); ++c) {
      RunRecord r;
      r.scenario = s;
      r.controller = c;
      runs.push_back(std::move(r));
    }
  }
  const int n = static_cast<int>(runs.size());
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads)
  for (int i = 0; i < n; ++i) SimulateRun(study, &runs[i]);
  return runs;
}

}  // namespace scaratune
