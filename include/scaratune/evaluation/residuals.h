// Least-squares residuals of the Ceres backend: tracking errors (and
// weighted torques) of the residual scenarios, as a templated functor that
// runs the simulator on double or on ceres::Jet.
//   r = √w_k · e_j(t_k)   and, if torque_weight w > 0,   √(w · w_k) · tau_j(t_k)
// "samples": t_k uniform at sample_step plus 20 points per decade from 0.1 µs
// (so the microsecond transients of the paper's gains are seen) and w_k the
// trapezoid weights: ½Σr² ≈ ½(ISE + w · control energy).
// "quadrature": t_k and w_k the metrics' 5 Gauss–Legendre nodes and weights on
// every step of the candidate's own solution, so ½Σr² is ½(ISE + w · control
// energy) as the metrics compute them, to round-off. Ceres fixes the number
// of residuals, while the steps change with the candidate: the residuals are
// padded with zeros up to a capacity of 4 times the steps of the spec's point
// (at least 1000 steps per scenario), and a candidate that needs more fails
// its evaluation (Ceres then shortens its step).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "scaratune/metrics/metrics.h"
#include "scaratune/study/parameters.h"
#include "scaratune/study/spec.h"

namespace scaratune {

class TrackingResiduals {
 public:
  // u[0] holds the parameters on the unit cube (parameters.h).
  TrackingResiduals(const Study& study, const ParameterSpace& space, const OptimizerOptions& options)
      : study_(study), space_(space), options_(options) {
    const std::string prefix = "/controllers/" + std::to_string(options.residual_controller);
    for (std::size_t i = 0; i < space.size(); ++i) relative_.push_back(space[i].path.substr(prefix.size()));
    // Sample times: uniform at sample_step, plus 20 per decade from 0.1 µs so
    // that millisecond transients are seen; trapezoid weights make
    // Σ w_k e(t_k)² approximate ∫e² dt.
    const double T = study.simulation.duration;
    std::vector<double> t{0.0};
    for (int k = 1; k * options.sample_step <= T * (1 + 1e-12); ++k) t.push_back(std::min(k * options.sample_step, T));
    for (double v = 1e-7; v < T; v *= std::pow(10.0, 1.0 / 20.0)) t.push_back(v);
    t.push_back(T);
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end(), [](double a, double b) { return b - a < 1e-12; }), t.end());
    for (std::size_t k = 1; k < t.size(); ++k) {
      const double right = k + 1 < t.size() ? t[k + 1] : t[k];
      times_.push_back(t[k]);
      weights_.push_back(0.5 * (right - t[k - 1]));
    }
    per_sample_ = options.torque_weight > 0.0 ? 4 : 2;
    if (options.quadrature_residuals) {
      const ControllerParams<double>& c = study.controllers[options.residual_controller].params;
      for (std::size_t s : options.residual_scenarios) {
        const SimulationResult<double> run =
            Simulate<double>(study.controller_model, c, study.scenarios[s], study.simulation);
        step_capacity_.push_back(std::max<std::size_t>(1000, 4 * run.solution.segments.size()));
      }
    }
  }

  const std::vector<double>& times() const { return times_; }
  const std::vector<double>& weights() const { return weights_; }

  int NumResiduals() const {
    if (options_.quadrature_residuals) {
      std::size_t steps = 0;
      for (std::size_t c : step_capacity_) steps += c;
      return static_cast<int>(steps * 5) * per_sample_;
    }
    return static_cast<int>(options_.residual_scenarios.size() * times_.size()) * per_sample_;
  }

  template <typename T>
  bool operator()(T const* const* u, T* residuals) const {
    ControllerParams<T> c = CastGains<T>(study_.controllers[options_.residual_controller].params);
    for (std::size_t i = 0; i < space_.size(); ++i) {
      if (!SetControllerGain(relative_[i], space_.ToValue(i, u[0][i]), &c)) return false;
    }
    if (!IsMdPositiveDefinite(c.pch)) return false;
    int k = 0;
    for (std::size_t n = 0; n < options_.residual_scenarios.size(); ++n) {
      const ScenarioOptions& scenario = study_.scenarios[options_.residual_scenarios[n]];
      const SimulationResult<T> run = Simulate<T>(study_.controller_model, c, scenario, study_.simulation);
      if (run.status != SolverStatus::kOk) return false;
      const ClosedLoop<T> loop(study_.controller_model, c, scenario);
      if (options_.quadrature_residuals) {
        if (!QuadratureResiduals(run, loop, scenario, step_capacity_[n], residuals, &k)) return false;
        continue;
      }
      for (std::size_t i = 0; i < times_.size(); ++i) {
        const double t = times_[i];
        const double w_e = std::sqrt(weights_[i]);
        const double w_tau = std::sqrt(options_.torque_weight * weights_[i]);
        const std::size_t seg = run.solution.Find(t);
        const Vec4<T> x = run.solution.segments[seg].Evaluate(t);
        const ReferenceSample ref = EvaluateReference(scenario.reference, t);
        residuals[k++] = w_e * (x(0) - ref.qd(0));
        residuals[k++] = w_e * (x(1) - ref.qd(1));
        if (per_sample_ == 4) {
          const Vec2<T> tau = loop.AppliedTorque(t, x, run.modes[run.solution.segments[seg].mode]);
          residuals[k++] = w_tau * tau(0);
          residuals[k++] = w_tau * tau(1);
        }
      }
    }
    return true;
  }

 private:
  // One scenario's residuals at the Gauss nodes of its steps, then zeros up
  // to `capacity` steps; false if the run has more steps.
  template <typename T>
  bool QuadratureResiduals(const SimulationResult<T>& run, const ClosedLoop<T>& loop, const ScenarioOptions& scenario,
                           std::size_t capacity, T* residuals, int* k) const {
    const std::vector<Segment<T, 4>>& segs = run.solution.segments;
    if (segs.size() > capacity) return false;
    for (const Segment<T, 4>& seg : segs) {
      const double mid = 0.5 * (seg.t0 + seg.t_end), half = 0.5 * (seg.t_end - seg.t0);
      for (int g = 0; g < 5; ++g) {
        const double t = mid + half * internal::kGaussNode[g];
        const double w = half * internal::kGaussWeight[g];
        const Vec4<T> x = seg.Evaluate(t);
        const ReferenceSample ref = EvaluateReference(scenario.reference, t);
        residuals[(*k)++] = std::sqrt(w) * (x(0) - ref.qd(0));
        residuals[(*k)++] = std::sqrt(w) * (x(1) - ref.qd(1));
        if (per_sample_ == 4) {
          const Vec2<T> tau = loop.AppliedTorque(t, x, run.modes[seg.mode]);
          residuals[(*k)++] = std::sqrt(options_.torque_weight * w) * tau(0);
          residuals[(*k)++] = std::sqrt(options_.torque_weight * w) * tau(1);
        }
      }
    }
    for (std::size_t i = segs.size() * 5 * per_sample_; i < capacity * 5 * per_sample_; ++i) residuals[(*k)++] = T(0.0);
    return true;
  }

  const Study& study_;
  const ParameterSpace& space_;
  OptimizerOptions options_;
  std::vector<std::string> relative_;
  std::vector<double> times_;
  std::vector<double> weights_;
  int per_sample_ = 2;
  std::vector<std::size_t> step_capacity_;  // quadrature residuals: steps per residual scenario
};

}  // namespace scaratune
