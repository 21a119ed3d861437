// Least-squares residuals of the Ceres backend: sampled tracking errors (and
// weighted torques) of the residual scenarios, as a templated functor that
// runs the simulator on double or on ceres::Jet.
//   r = √w_k · e_j(t_k)   and, if torque_weight w > 0,   √(w · w_k) · tau_j(t_k)
// with t_k uniform at sample_step plus 20 points per decade from 0.1 µs (so
// the microsecond transients of the paper's gains are seen) and w_k the
// trapezoid weights: ½Σr² ≈ ½(ISE + w · control energy).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "scaratune/parameters.h"
#include "scaratune/spec.h"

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
  }

  const std::vector<double>& times() const { return times_; }
  const std::vector<double>& weights() const { return weights_; }

  int NumResiduals() const {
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
    for (std::size_t s : options_.residual_scenarios) {
      const ScenarioOptions& scenario = study_.scenarios[s];
      const SimulationResult<T> run = Simulate<T>(study_.controller_model, c, scenario, study_.simulation);
      if (run.status != SolverStatus::kOk) return false;
      const ClosedLoop<T> loop(study_.controller_model, c, scenario);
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
  const Study& study_;
  const ParameterSpace& space_;
  OptimizerOptions options_;
  std::vector<std::string> relative_;
  std::vector<double> times_;
  std::vector<double> weights_;
  int per_sample_ = 2;
};

}  // namespace scaratune
