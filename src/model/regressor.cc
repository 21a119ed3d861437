#include "scaratune/model/regressor.h"

#include <cmath>

namespace scaratune {

const char* InertialParameterName(int k) {
  static const char* const kNames[kParametersPerBody] = {"m",   "mx",  "my",  "mz",  "Ixx",
                                                         "Ixy", "Iyy", "Ixz", "Iyz", "Izz"};
  if (k < 0 || k >= kParametersPerBody)
    throw std::invalid_argument("InertialParameterName: no parameter " + std::to_string(k));
  return kNames[k];
}

bool RegressorOptions::IsValid(std::string* error) const {
  if (coulomb_friction && (!(coulomb_velocity > 0.0) || !std::isfinite(coulomb_velocity))) {
    *error = "coulomb_velocity must be a positive finite number (the tanh smoothing of sign(dq))";
    return false;
  }
  return true;
}

int StandardParameterCount(int dof, const RegressorOptions& options) {
  return (kParametersPerBody + (options.viscous_friction ? 1 : 0) + (options.coulomb_friction ? 1 : 0)) * dof;
}

std::vector<std::string> StandardParameterNames(const Chain& chain, const RegressorOptions& options) {
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(StandardParameterCount(chain.dof(), options)));
  for (const BodyInertia& body : chain.bodies) {
    for (int k = 0; k < kParametersPerBody; ++k) names.push_back(body.link + "." + InertialParameterName(k));
  }
  if (options.viscous_friction) {
    for (const ChainJoint& joint : chain.joints) names.push_back(joint.name + ".Fv");
  }
  if (options.coulomb_friction) {
    for (const ChainJoint& joint : chain.joints) names.push_back(joint.name + ".Fc");
  }
  return names;
}

}  // namespace scaratune
