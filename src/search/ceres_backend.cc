#include "scaratune/search/ceres_backend.h"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>

#include "scaratune/evaluation/journal.h"
#include "scaratune/evaluation/residuals.h"

namespace scaratune {

namespace {

class RecordIterations : public ceres::IterationCallback {
 public:
  RecordIterations(const Evaluator& evaluator, const ScalarProblem& problem, const std::vector<double>& unit,
                   const TuneControl& control, long budget, std::vector<EvaluationRecord>* records)
      : evaluator_(evaluator), problem_(problem), unit_(unit), control_(control), budget_(budget), records_(records) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    EvaluationRecord rec;
    rec.values = evaluator_.space().Values(unit_);
    rec.result = JournaledEvaluate(evaluator_, control_.journal, "tune/ceres/" + std::to_string(records_->size()),
                                   rec.values);
    records_->push_back(std::move(rec));
    const long last = static_cast<long>(records_->size()) - 1;
    if (best_ < 0 || ProblemBetter(problem_, (*records_)[last].result, (*records_)[best_].result)) best_ = last;
    const CostResult& r = (*records_)[last].result;
    if (ProblemFeasible(problem_, r) && (!best_feasible_ || r.cost < *best_feasible_)) best_feasible_ = r.cost;
    if (control_.progress) {
      control_.progress(TuneProgress{"Levenberg-Marquardt iteration " + std::to_string(records_->size() - 1),
                                     static_cast<long>(records_->size()), budget_, best_feasible_});
    }
    if (control_.stop && control_.stop->load()) return ceres::SOLVER_ABORT;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const Evaluator& evaluator_;
  const ScalarProblem& problem_;
  const std::vector<double>& unit_;
  const TuneControl& control_;
  long budget_;
  std::vector<EvaluationRecord>* records_;
  long best_ = -1;
  std::optional<double> best_feasible_;
};

}  // namespace

void TuneWithCeres(const Evaluator& evaluator, const TuningOptions& tuning, const TuneControl& control,
                   TuningResult* result) {
  const ParameterSpace& space = evaluator.space();
  const std::size_t n = space.size();
  std::vector<double> unit = space.Units(space.InitialValues());
  std::vector<EvaluationRecord> records;

  auto* functor = new TrackingResiduals(evaluator.study(), space, tuning.optimizer);
  const int num_residuals = functor->NumResiduals();
  // Ceres takes ownership of the functor and the cost function.
  auto* cost = new ceres::DynamicAutoDiffCostFunction<TrackingResiduals, 12>(functor);
  cost->AddParameterBlock(static_cast<int>(n));
  cost->SetNumResiduals(num_residuals);
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, unit.data());
  for (std::size_t i = 0; i < n; ++i) {
    problem.SetParameterLowerBound(unit.data(), static_cast<int>(i), 0.0);
    problem.SetParameterUpperBound(unit.data(), static_cast<int>(i), 1.0);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = static_cast<int>(tuning.optimizer.max_iterations);
  options.update_state_every_iteration = true;
  options.function_tolerance = tuning.optimizer.function_tolerance;
  options.gradient_tolerance = tuning.optimizer.gradient_tolerance;
  options.parameter_tolerance = tuning.optimizer.parameter_tolerance;
  options.logging_type = ceres::SILENT;
  const ScalarProblem tuning_problem = TuningProblem(tuning);
  // Iteration 0, every iteration and the final point.
  const long budget = static_cast<long>(tuning.optimizer.max_iterations) + 2;
  RecordIterations callback(evaluator, tuning_problem, unit, control, budget, &records);
  options.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  // The point Ceres ends at, if the callback did not record it already (not
  // after an interruption: a resumed run would end elsewhere).
  const std::vector<double> final_values = space.Values(unit);
  const bool interrupted = control.stop && control.stop->load();
  if (!interrupted && (records.empty() || records.back().values != final_values)) {
    EvaluationRecord rec;
    rec.values = final_values;
    rec.result = JournaledEvaluate(evaluator, control.journal, "tune/ceres-final/0", rec.values);
    records.push_back(std::move(rec));
  }
  for (std::size_t i = 0; i < records.size(); ++i) records[i].evaluation = static_cast<long>(i) + 1;
  result->summary.termination_reason = ceres::TerminationTypeToString(summary.termination_type);
  if (control.stop && control.stop->load() && summary.termination_type == ceres::USER_FAILURE) {
    result->summary.termination_reason = "interrupted";
  }
  result->summary.message = summary.message;
  result->summary.details = {{"ceres_brief_report", summary.BriefReport()},
                             {"initial_least_squares_cost", summary.initial_cost},
                             {"final_least_squares_cost", summary.final_cost},
                             {"iterations", summary.iterations.size()},
                             {"residual_evaluations", summary.num_residual_evaluations},
                             {"jacobian_evaluations", summary.num_jacobian_evaluations},
                             {"residuals", num_residuals}};
  result->history = std::move(records);
}

}  // namespace scaratune
