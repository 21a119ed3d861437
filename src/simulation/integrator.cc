#include "scaratune/simulation/integrator.h"

#include <cmath>

#include <Eigen/Dense>

#include "core/options_check.h"

namespace scaratune {

const char* ToString(IntegratorType type) {
  switch (type) {
    case IntegratorType::kAdaptive:
      return "adaptive";
    case IntegratorType::kRk4:
      return "rk4";
  }
  return "unknown";
}

bool FromString(const std::string& name, IntegratorType* type) {
  if (name == "adaptive") {
    *type = IntegratorType::kAdaptive;
  } else if (name == "rk4") {
    *type = IntegratorType::kRk4;
  } else {
    return false;
  }
  return true;
}

const char* ToString(SolverStatus status) {
  switch (status) {
    case SolverStatus::kOk:
      return "ok";
    case SolverStatus::kNonFiniteState:
      return "non_finite_state";
    case SolverStatus::kBoundExceeded:
      return "bound_exceeded";
    case SolverStatus::kStepSizeUnderflow:
      return "step_size_underflow";
    case SolverStatus::kNewtonFailure:
      return "newton_failure";
    case SolverStatus::kSingularSensitivity:
      return "singular_sensitivity";
    case SolverStatus::kMaxSteps:
      return "max_steps";
    case SolverStatus::kInternalError:
      return "internal_error";
  }
  return "unknown";
}

bool IntegratorOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  // Below 1e-13 the error test asks for less than ~500 ulp per step: the step
  // size collapses into round-off instead of meeting it.
  if (!(rtol >= 1e-13 && rtol < 1.0)) return check.Fail("rtol", "rtol must be a number in [1e-13, 1)", rtol);
  if (!(atol > 0.0) || !std::isfinite(atol)) return check.Fail("atol", "atol must be a positive finite number", atol);
  if (type == IntegratorType::kRk4 && (!(rk4_step > 0.0) || !std::isfinite(rk4_step))) {
    return check.Fail("rk4_step", "the rk4 step must be a positive finite number", rk4_step);
  }
  if (!(radau_fixed_step >= 0.0) || !std::isfinite(radau_fixed_step)) {
    return check.Fail("radau_fixed_step", "radau_fixed_step must be 0 (adaptive) or a positive finite step",
                      radau_fixed_step);
  }
  if (max_steps < 1 || max_steps > 1000000000L) {
    return check.FailInteger("max_steps", "max_steps must be an integer in [1, 1e9]", max_steps);
  }
  if (!(divergence_bound > 0.0)) return check.Fail("divergence_bound", "divergence_bound must be positive", divergence_bound);
  return true;
}

namespace radau5 {
Eigen::Matrix3d DenseOutputMatrix() {
  Eigen::Matrix3d vandermonde;
  for (int i = 0; i < 3; ++i) {
    double power = 1.0;
    for (int k = 0; k < 3; ++k) {
      power *= kC[i];
      vandermonde(i, k) = power;
    }
  }
  return vandermonde.inverse();
}
}  // namespace radau5

}  // namespace scaratune
