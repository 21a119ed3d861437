#include "scaratune/integrator.h"

#include <Eigen/Dense>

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
    case SolverStatus::kDiverged:
      return "diverged";
    case SolverStatus::kMaxSteps:
      return "max_steps";
  }
  return "unknown";
}

bool IntegratorOptions::IsValid(std::string* error) const {
  if (!(rtol > 0.0) || !(rtol < 1.0)) {
    *error = "rtol must be in (0, 1)";
    return false;
  }
  if (!(atol > 0.0) || !std::isfinite(atol)) {
    *error = "atol must be a positive finite number";
    return false;
  }
  if (type == IntegratorType::kRk4 && (!(rk4_step > 0.0) || !std::isfinite(rk4_step))) {
    *error = "the rk4 step must be a positive finite number";
    return false;
  }
  if (max_steps <= 0) {
    *error = "max_steps must be positive";
    return false;
  }
  if (!(divergence_bound > 0.0)) {
    *error = "divergence_bound must be positive";
    return false;
  }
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
