// Helpers of the identification tests (regressor, base parameters, least
// squares, physical consistency): robots from data/robots/, Orocos KDL chains
// from urdfdom's model (the oracle, as in rigid_body_dynamics_test.cc, whose
// helpers these copy so that that file stays as it is), random chains as URDF
// text, and random numbers that are the same on every standard library
// (mt19937's raw output is specified; std::uniform_real_distribution and
// std::normal_distribution are not).
#pragma once

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <kdl/chain.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "scaratune/model/chain.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"
#include "test_util.h"

namespace scaratune {
namespace identification_test {

inline std::string RobotPath(const std::string& name) {
  return std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/" + name;
}

inline const std::vector<std::string>& ShippedUrdfs() {
  static const std::vector<std::string> names = {"paper_scara.urdf", "scara_flange.urdf", "planar3.urdf",
                                                 "ur5_like.urdf"};
  return names;
}

using scaratune_test::ReadText;

// ---- portable random numbers ----

class Random {
 public:
  explicit Random(unsigned seed) : rng_(seed) {}
  // Uniform in (lo, hi), from 32 raw bits.
  double Uniform(double lo, double hi) { return lo + (hi - lo) * ((static_cast<double>(rng_()) + 0.5) / 4294967296.0); }
  // Standard normal by Box–Muller (both values used).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = Uniform(0.0, 1.0), u2 = Uniform(0.0, 1.0);
    const double radius = std::sqrt(-2.0 * std::log(u1));
    spare_ = radius * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return radius * std::cos(2.0 * M_PI * u2);
  }
  Eigen::VectorXd Vector(int n, double bound) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = Uniform(-bound, bound);
    return v;
  }
  // Within the joint limits where finite, else ±π rad / ±0.5 m.
  Eigen::VectorXd Position(const Chain& chain) {
    Eigen::VectorXd q(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) {
      const ChainJoint& joint = chain.joints[static_cast<std::size_t>(i)];
      const double fallback = joint.type == JointType::kPrismatic ? 0.5 : M_PI;
      const double lo = std::isfinite(joint.limits.lower) ? joint.limits.lower : -fallback;
      const double hi = std::isfinite(joint.limits.upper) ? joint.limits.upper : fallback;
      q(i) = Uniform(lo, hi);
    }
    return q;
  }
  std::mt19937& engine() { return rng_; }

 private:
  std::mt19937 rng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// ---- KDL from urdfdom's model (rigid_body_dynamics_test.cc) ----

inline KDL::Frame ToKdl(const urdf::Pose& pose) {
  return KDL::Frame(KDL::Rotation::Quaternion(pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w),
                    KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

inline KDL::RigidBodyInertia ToKdl(const urdf::InertialSharedPtr& in) {
  if (!in) return KDL::RigidBodyInertia::Zero();
  const KDL::Frame origin = ToKdl(in->origin);
  const KDL::RotationalInertia I(in->ixx, in->iyy, in->izz, in->ixy, in->ixz, in->iyz);
  const KDL::RigidBodyInertia turned = origin.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), I);
  return KDL::RigidBodyInertia(in->mass, origin.p, turned.getRotationalInertia());
}

inline KDL::Chain KdlChainFromUrdf(const std::string& xml, const std::string& tip) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw std::runtime_error("urdfdom rejects the test's URDF");
  std::vector<urdf::JointConstSharedPtr> path;
  for (auto link = model->getLink(tip); link->parent_joint;
       link = model->getLink(link->parent_joint->parent_link_name)) {
    path.insert(path.begin(), link->parent_joint);
  }
  KDL::Chain chain;
  for (const auto& joint : path) {
    const KDL::Frame F = ToKdl(joint->parent_to_joint_origin_transform);
    const KDL::Vector axis(joint->axis.x, joint->axis.y, joint->axis.z);
    KDL::Joint kdl_joint(joint->name, KDL::Joint::Fixed);
    if (joint->type == urdf::Joint::REVOLUTE || joint->type == urdf::Joint::CONTINUOUS) {
      kdl_joint = KDL::Joint(joint->name, F.p, F.M * axis, KDL::Joint::RotAxis);
    } else if (joint->type == urdf::Joint::PRISMATIC) {
      kdl_joint = KDL::Joint(joint->name, F.p, F.M * axis, KDL::Joint::TransAxis);
    }
    chain.addSegment(
        KDL::Segment(joint->child_link_name, kdl_joint, F, ToKdl(model->getLink(joint->child_link_name)->inertial)));
  }
  return chain;
}

// KDL's ChainIdSolver_RNE: τ = M q̈ + C q̇ + g, gravity a_g.
inline Eigen::VectorXd KdlInverseDynamics(const KDL::Chain& chain, const Eigen::Vector3d& gravity,
                                          const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                          const Eigen::VectorXd& ddq) {
  const unsigned n = chain.getNrOfJoints();
  KDL::ChainIdSolver_RNE rnea(chain, KDL::Vector(gravity(0), gravity(1), gravity(2)));
  KDL::JntArray kq(n), kdq(n), kddq(n), tau(n);
  kq.data = q;
  kdq.data = dq;
  kddq.data = ddq;
  const KDL::Wrenches no_external(chain.getNrOfSegments(), KDL::Wrench::Zero());
  if (rnea.CartToJnt(kq, kdq, kddq, no_external, tau) != 0) throw std::runtime_error("KDL's RNE failed");
  return tau.data;
}

// ---- random chains (rigid_body_dynamics_test.cc's generator) ----

inline std::string Triple(double a, double b, double c) {
  char text[96];
  std::snprintf(text, sizeof text, "%.17g %.17g %.17g", a, b, c);
  return text;
}

inline std::string RandomOrigin(Random& rng, double reach) {
  return "<origin xyz=\"" + Triple(rng.Uniform(-reach, reach), rng.Uniform(-reach, reach), rng.Uniform(-reach, reach)) +
         "\" rpy=\"" + Triple(rng.Uniform(-M_PI, M_PI), rng.Uniform(-M_PI / 2, M_PI / 2), rng.Uniform(-M_PI, M_PI)) +
         "\"/>";
}

// A box's inertia turned by a random rotation, in a random <inertial> frame.
inline std::string RandomInertial(Random& rng) {
  const double m = rng.Uniform(0.3, 3.0);
  const double a = rng.Uniform(0.05, 0.4), b = rng.Uniform(0.05, 0.4), c = rng.Uniform(0.05, 0.4);
  const Eigen::Vector3d principal(m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12);
  const Eigen::Vector4d quaternion(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  const Eigen::Matrix3d Q = Eigen::Quaterniond(quaternion).normalized().toRotationMatrix();
  const Eigen::Matrix3d I = Q * principal.asDiagonal() * Q.transpose();
  char text[512];
  std::snprintf(text, sizeof text,
                "<mass value=\"%.17g\"/><inertia ixx=\"%.17g\" ixy=\"%.17g\" ixz=\"%.17g\" iyy=\"%.17g\" "
                "iyz=\"%.17g\" izz=\"%.17g\"/>",
                m, I(0, 0), I(0, 1), I(0, 2), I(1, 1), I(1, 2), I(2, 2));
  return "<inertial>" + RandomOrigin(rng, 0.2) + text + "</inertial>";
}

// `moving` revolute, continuous or prismatic joints with random unit axes, a
// fixed link with mass before some of them, and a fixed tip link with mass.
inline std::string RandomChainUrdf(unsigned seed, int moving) {
  Random rng(seed);
  std::string xml = "<robot name=\"random\"><link name=\"l0\">" + RandomInertial(rng) + "</link>";
  int link = 0;
  const auto add = [&](const std::string& type, const std::string& joint_extra) {
    const std::string parent = "l" + std::to_string(link), child = "l" + std::to_string(++link);
    xml += "<joint name=\"j" + std::to_string(link) + "\" type=\"" + type + "\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/>" + RandomOrigin(rng, 0.4) + joint_extra + "</joint>";
    xml += "<link name=\"" + child + "\">" + RandomInertial(rng) + "</link>";
  };
  for (int k = 0; k < moving; ++k) {
    if (rng.Uniform(0, 1) < 0.3) add("fixed", "");
    Eigen::Vector3d axis(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    axis.normalize();
    const std::string axis_xml = "<axis xyz=\"" + Triple(axis(0), axis(1), axis(2)) + "\"/>";
    const double kind = rng.Uniform(0, 1);
    if (kind < 0.4) {
      add("revolute", axis_xml + "<limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"2\"/>");
    } else if (kind < 0.7) {
      add("continuous", axis_xml);
    } else {
      add("prismatic", axis_xml + "<limit lower=\"-0.5\" upper=\"0.5\" effort=\"100\" velocity=\"1\"/>");
    }
  }
  add("fixed", "");
  return xml + "</robot>";
}

// The torque of a chain with friction, from RNEA (not from the regressor):
// τ = InverseDynamics + Fv q̇ + Fc tanh(q̇ / v_s), Fv, Fc the joints' damping and friction.
inline Eigen::VectorXd TrueTorque(const Chain& chain, const Eigen::Vector3d& gravity, const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq, double coulomb_velocity) {
  Eigen::VectorXd tau =
      InverseDynamics(chain, JointVector<double>(q), JointVector<double>(dq), JointVector<double>(ddq), gravity);
  for (int j = 0; j < chain.dof(); ++j) {
    const ChainJoint& joint = chain.joints[static_cast<std::size_t>(j)];
    tau(j) += joint.damping * dq(j) + joint.friction * std::tanh(dq(j) / coulomb_velocity);
  }
  return tau;
}

}  // namespace identification_test
}  // namespace scaratune
