#include "scaratune/model/chain.h"

#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace scaratune {

const char* ToString(JointType type) { return type == JointType::kRevolute ? "revolute" : "prismatic"; }

namespace {

std::string Describe(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(9);
  out << "(" << v(0) << ", " << v(1) << ", " << v(2) << ")";
  return out.str();
}

}  // namespace

bool CheckRotationalInertia(const Eigen::Matrix3d& inertia, bool definite, std::string* error) {
  if (!inertia.allFinite()) {
    *error = "inertia is not finite";
    return false;
  }
  const double scale = inertia.cwiseAbs().maxCoeff();
  if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    *error = "inertia is not symmetric";
    return false;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d J = eigen.eigenvalues();  // principal moments, ascending
  const double trace = J.sum();
  // Rounding of the moments as printed in a file and of the eigen-solve.
  const double slack = 1e-9 * std::abs(trace);
  if (definite ? !(J(0) > 0.0) : !(J(0) >= -slack)) {
    *error = std::string("inertia is not positive ") + (definite ? "definite" : "semi-definite") +
             ": principal moments " + Describe(J) + " kg·m²";
    return false;
  }
  // J(2) is the largest: J(2) ≤ J(0) + J(1) is the only inequality that can fail.
  if (J(2) > J(0) + J(1) + slack) {
    *error = "inertia breaks the triangle inequality: principal moments " + Describe(J) +
             " kg·m², and the largest exceeds the sum of the other two";
    return false;
  }
  return true;
}

template <>
bool ChainTpl<double>::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    *error = what;
    return false;
  };
  if (joints.empty()) return fail("the chain has no moving joint");
  if (bodies.size() != joints.size()) {
    return fail("the chain has " + std::to_string(joints.size()) + " joints but " + std::to_string(bodies.size()) +
                " bodies");
  }
  for (const ChainJoint& joint : joints) {
    const std::string where = "joint '" + joint.name + "': ";
    if (!joint.axis.allFinite() || std::abs(joint.axis.norm() - 1.0) > 1e-9) {
      return fail(where + "axis " + Describe(joint.axis) + " is not a unit vector");
    }
    if (!joint.origin_translation.allFinite() || !joint.origin_rotation.allFinite()) {
      return fail(where + "origin is not finite");
    }
    const Eigen::Matrix3d& R = joint.origin_rotation;
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9 || R.determinant() < 0.0) {
      return fail(where + "origin rotation is not a rotation");
    }
    if (joint.limits.lower > joint.limits.upper) return fail(where + "lower limit above the upper one");
  }
  for (const BodyInertia& body : bodies) {
    const std::string where = "link '" + body.link + "': ";
    if (!(body.mass > 0.0) || !std::isfinite(body.mass)) {
      return fail(where + "mass " + std::to_string(body.mass) + " kg is not positive and finite");
    }
    if (!body.com.allFinite()) return fail(where + "centre of mass is not finite");
    std::string why;
    if (!CheckRotationalInertia(body.inertia, /*definite=*/true, &why)) return fail(where + why);
  }
  return true;
}

}  // namespace scaratune
