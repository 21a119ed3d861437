// A serial robot arm as a constant description (Pinocchio's Model; the
// per-call workspace lives inside the algorithms of rigid_body_dynamics.h).
//
// Joints run from the root (the fixed base) to the tip. Joint i moves body i;
// body i's frame is the URDF frame of the link that joint i moves, so its pose
// in body i−1's frame (the base frame for i = 0) is
//     revolute:  (R_i Rot(a_i, q_i),  p_i)
//     prismatic: (R_i,                p_i + R_i a_i q_i)
// where (R_i, p_i) is the joint's origin (URDF <origin>, composed with every
// fixed joint between the two moving ones) and a_i the unit axis in body i's
// frame (URDF <axis>; a continuous joint is revolute without position limits).
// Each body carries mass, centre of mass and rotational inertia about the
// centre of mass in its own frame, with the links fixed to it merged in.
//
// ChainTpl<S> holds the numbers in the scalar S: Chain (S = double) is what
// the URDF reader returns; cast<U>() makes a chain whose link parameters carry
// derivatives (S = ceres::Jet). The algorithms take a ChainTpl<double> with
// any state scalar, so a Jet state never needs a cast.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace scaratune {

enum class JointType { kRevolute, kPrismatic };
const char* ToString(JointType type);

// As read from the URDF <limit>; what is absent is infinite. Units: rad, rad/s,
// N·m for a revolute joint; m, m/s, N for a prismatic one.
struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double velocity = std::numeric_limits<double>::infinity();
  double effort = std::numeric_limits<double>::infinity();
};

template <typename S>
struct ChainJointTpl {
  using Vector3 = Eigen::Matrix<S, 3, 1>;
  using Matrix3 = Eigen::Matrix<S, 3, 3>;

  std::string name;
  JointType type = JointType::kRevolute;
  Vector3 axis = Vector3::UnitZ();                       // a_i: unit, body i's frame
  Matrix3 origin_rotation = Matrix3::Identity();         // R_i: body i's axes in body i−1's
  Vector3 origin_translation = Vector3::Zero();          // p_i: m, in body i−1's frame
  JointLimits limits;
  double damping = 0.0;   // URDF <dynamics damping>: N·m·s/rad or N·s/m (kept, unused here)
  double friction = 0.0;  // URDF <dynamics friction>: N·m or N (kept, unused here)
};

template <typename S>
struct BodyInertiaTpl {
  using Vector3 = Eigen::Matrix<S, 3, 1>;
  using Matrix3 = Eigen::Matrix<S, 3, 3>;

  std::string link;                       // the URDF link moved by the joint
  std::vector<std::string> merged_links;  // links fixed to it, merged into these numbers
  S mass = S(0.0);                        // m, kg
  Vector3 com = Vector3::Zero();          // c, m, in the body frame
  Matrix3 inertia = Matrix3::Zero();      // Ī_c, kg·m², about c, body axes
};

template <typename S>
struct ChainTpl {
  using Scalar = S;
  using Vector3 = Eigen::Matrix<S, 3, 1>;
  using Matrix3 = Eigen::Matrix<S, 3, 3>;

  std::string name;       // URDF <robot name>
  std::string root_link;  // the fixed base
  std::string tip_link;
  std::vector<ChainJointTpl<S>> joints;  // moving joints, root to tip
  std::vector<BodyInertiaTpl<S>> bodies;  // bodies[i] moves with joints[i]
  // The tip link's frame in the last body's frame (identity unless fixed links follow).
  Matrix3 tip_rotation = Matrix3::Identity();
  Vector3 tip_translation = Vector3::Zero();

  int dof() const { return static_cast<int>(joints.size()); }
  std::vector<std::string> JointNames() const;
  std::vector<std::string> LinkNames() const;  // bodies[i].link

  // One rule at a time, the first broken one in *error (naming the joint or
  // link): as many bodies as joints, at least one joint, unit axes (|a| = 1
  // within 1e-9), finite origins with orthonormal rotations, positive finite
  // masses, finite centres of mass, inertias symmetric positive-definite whose
  // principal moments satisfy the triangle inequality (each at most the sum of
  // the other two, within 1e-9 of the trace). Defined for S = double; check
  // the double chain before casting it.
  bool IsValid(std::string* error) const;

  template <typename U>
  ChainTpl<U> cast() const;
};

using Chain = ChainTpl<double>;
using ChainJoint = ChainJointTpl<double>;
using BodyInertia = BodyInertiaTpl<double>;

template <>
bool ChainTpl<double>::IsValid(std::string* error) const;

// Whether a symmetric rotational inertia is positive semi-definite (definite
// if `definite`) and its principal moments satisfy the triangle inequality;
// otherwise false with the reason in *error. Shared by Chain::IsValid and the
// URDF reader (which checks every <inertial> before merging).
bool CheckRotationalInertia(const Eigen::Matrix3d& inertia, bool definite, std::string* error);

// ---------------------------------------------------------------------------

template <typename S>
std::vector<std::string> ChainTpl<S>::JointNames() const {
  std::vector<std::string> names;
  names.reserve(joints.size());
  for (const auto& joint : joints) names.push_back(joint.name);
  return names;
}

template <typename S>
std::vector<std::string> ChainTpl<S>::LinkNames() const {
  std::vector<std::string> names;
  names.reserve(bodies.size());
  for (const auto& body : bodies) names.push_back(body.link);
  return names;
}

template <typename S>
template <typename U>
ChainTpl<U> ChainTpl<S>::cast() const {
  ChainTpl<U> out;
  out.name = name;
  out.root_link = root_link;
  out.tip_link = tip_link;
  out.tip_rotation = tip_rotation.template cast<U>();
  out.tip_translation = tip_translation.template cast<U>();
  out.joints.resize(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const auto& from = joints[i];
    auto& to = out.joints[i];
    to.name = from.name;
    to.type = from.type;
    to.axis = from.axis.template cast<U>();
    to.origin_rotation = from.origin_rotation.template cast<U>();
    to.origin_translation = from.origin_translation.template cast<U>();
    to.limits = from.limits;
    to.damping = from.damping;
    to.friction = from.friction;
  }
  out.bodies.resize(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const auto& from = bodies[i];
    auto& to = out.bodies[i];
    to.link = from.link;
    to.merged_links = from.merged_links;
    to.mass = U(from.mass);
    to.com = from.com.template cast<U>();
    to.inertia = from.inertia.template cast<U>();
  }
  return out;
}

}  // namespace scaratune
