// Plain options of a tuning study (the "tuning" block of a study file):
// parameters addressed by JSON pointer, objective terms and constraints over
// simulator metrics, and the optimizer. Parsed and validated by spec.h; used
// by parameters.h, cost.h and tuner.h.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/core/integer_range.h"
#include "scaratune/study/pagmo_options.h"

namespace scaratune {

// How a cost term reduces its per-sample values over an uncertainty set
// ("statistic" of a term with "over": "uncertainty"; computed by uncertainty/statistics.h).
enum class SampleStatistic { kMean, kWorst, kQuantile, kCvar, kFailureRate };
const char* ToString(SampleStatistic statistic);
bool FromString(const std::string& name, SampleStatistic* statistic);

enum class ParameterScale { kLinear, kLog };
const char* ToString(ParameterScale scale);
bool FromString(const std::string& name, ParameterScale* scale);

struct ParameterOptions {
  std::string path;  // JSON pointer into the resolved study document
  double lower = 0.0;
  double upper = 0.0;
  ParameterScale scale = ParameterScale::kLinear;
  double initial = 0.0;  // the value in the spec

  // Finite bounds, upper > lower, lower > 0 on a log scale, the initial value
  // within the bounds; *field "lower", "upper" or "path" (the initial value is
  // the one at the path). Whether the path points to a numeric field of the
  // study is the study's rule (Study::IsValid), which has the document.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

enum class JointSelector { kJoint1, kJoint2, kMax, kSum };
enum class Aggregate { kMean, kWorst };
const char* ToString(Aggregate aggregate);
bool FromString(const std::string& name, Aggregate* aggregate);

// One metric of one controller over one or more scenarios, reduced over the
// joints and then aggregated over the scenarios. A term "over": "uncertainty"
// takes that value on every sample of the study's uncertainty set and reduces
// the values by its statistic (cost.h says how failed samples count).
struct MetricTerm {
  std::string metric;                  // a name of JointMetricNames() or "control_energy"; "" for failure_rate
  std::vector<std::size_t> scenarios;  // indices into Study::scenarios
  std::size_t controller = 0;          // index into Study::controllers
  JointSelector joint = JointSelector::kMax;
  Aggregate aggregate = Aggregate::kMean;
  double weight = 1.0;
  double scale = 1.0;     // the term is weight · value / scale
  double penalty = 0.0;   // value used where the metric is null (never settles, ...)
  std::optional<double> max;  // constraints only: value ≤ max
  std::optional<double> min;  // constraints only: value ≥ min
  bool over_uncertainty = false;
  SampleStatistic statistic = SampleStatistic::kMean;  // if over_uncertainty
  double q = 0.95;  // level of kQuantile and kCvar

  // The term's own rules, in the study file's keys: "metric" (a metric name,
  // none for failure_rate), "scenario" (at least one), "weight", "scale",
  // "penalty", "statistic" (needs over_uncertainty), "q" (a level), "min" (not
  // above max). Which scenarios and controller exist, and which metrics a
  // scenario has, are the study's rules (Study::IsValid).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

enum class OptimizerLibrary { kNlopt, kCeres, kPagmo };

// Evaluation budgets of NLopt (main and local) and iterations of Ceres.
inline constexpr IntegerRange kMaxEvaluationsRange{1, 100000000L};
inline constexpr IntegerRange kRestartsRange{1, 1024};
inline constexpr IntegerRange kMaxIterationsRange{1, 100000L};

struct NloptLocalOptions {
  std::string algorithm = "LN_BOBYQA";
  long max_evaluations = 300;

  // *field "max_evaluations" (whether NLopt has the algorithm is the NLopt
  // backend's rule: search/study_check.h).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct OptimizerOptions {
  OptimizerLibrary library = OptimizerLibrary::kNlopt;
  // NLopt
  std::string algorithm = "LN_BOBYQA";  // NLopt name without the NLOPT_ prefix
  long max_evaluations = 500;
  double max_time_s = 0.0;  // 0 = no limit
  double xtol_rel = 0.0;    // 0 = unused
  double ftol_rel = 0.0;
  double ftol_abs = 0.0;
  std::uint64_t seed = 1;
  int restarts = 1;  // independent starts (the first at the spec's point), run in parallel
  std::optional<NloptLocalOptions> local;
  // Ceres
  long max_iterations = 50;
  // "samples": residuals at a time grid (sample_step, plus 20 per decade);
  // "quadrature": at the metrics' Gauss nodes on every step (residuals.h).
  bool quadrature_residuals = false;
  double sample_step = 0.01;    // s, spacing of the sampled tracking-error residuals
  double torque_weight = 0.0;   // weight of the sampled torque residuals
  std::vector<std::size_t> residual_scenarios;
  std::size_t residual_controller = 0;
  // Ceres' stopping rules (ceres::Solver::Options): |Δcost|/cost, max-norm of
  // the projected gradient, relative step norm. The gradient test is off by
  // default: the least-squares cost of tracking errors is tiny in absolute
  // terms (rad²·s), and Ceres' absolute test would stop at the start.
  double function_tolerance = 1e-6;
  double gradient_tolerance = 0.0;
  double parameter_tolerance = 1e-8;
  // pagmo (pagmo_options.h)
  PagmoOptions pagmo;

  // The rules of the library's own fields, in the optimizer block's keys:
  // NLopt "max_evaluations", "max_time", "xtol_rel", "ftol_rel", "ftol_abs",
  // "seed", "restarts", "local/max_evaluations"; Ceres "max_iterations",
  // "sample_step", "torque_weight", the three tolerances; pagmo
  // PagmoOptions::IsValid's (its fields sit in the same block). The NLopt
  // algorithm names and pagmo's own verdict are the backends'
  // (search/study_check.h); the residuals' scenarios and controller, the
  // study's (Study::IsValid).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// kNsga2, kMoead, kNspso: one pagmo population run (pagmo_backend.h) with the
// population, generations and seed of tuning.optimizer.
enum class ParetoMethod { kEpsilonConstraint, kWeightedSum, kNsga2, kMoead, kNspso };
const char* ToString(ParetoMethod method);
bool FromString(const std::string& name, ParetoMethod* method);

// The "pareto" block: 2 or 3 objectives (same form as tuning objectives);
// parameters, constraints and optimizer come from the tuning block.
inline constexpr IntegerRange kParetoPointsRange{2, 1000};

struct ParetoOptions {
  std::vector<MetricTerm> objectives;
  ParetoMethod method = ParetoMethod::kEpsilonConstraint;
  int points = 8;  // ε levels per secondary objective, or weight vectors
  std::optional<std::vector<double>> reference_point;

  // 2 or 3 objectives, each a valid term ("objectives/1/scale"), "points",
  // "reference_point" (one finite number per objective). The method's
  // library is the study's rule (it lives in the tuning block).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

inline constexpr IntegerRange kTuningThreadsRange{0, 256};  // 0 = all cores

struct TuningOptions {
  std::vector<ParameterOptions> parameters;
  std::vector<MetricTerm> objective;
  std::vector<MetricTerm> constraints;
  OptimizerOptions optimizer;
  int threads = 0;              // 0 = all cores
  double failure_cost = 1e6;    // cost of a candidate whose simulation fails or that is infeasible (Md)

  // Every rule of the tuning block's own values, by its keys:
  // "parameters/0/upper", "parameters/1/path" (listed twice), "objective/0/weight",
  // "constraints/0" (a constraint needs max or min), "optimizer/population",
  // "threads", "failure_cost". The rules across blocks (parameter paths into
  // the study, terms' scenarios, the Ceres backend's needs) are Study::IsValid's.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

}  // namespace scaratune
