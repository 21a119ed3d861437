// Tests of rigid_body_dynamics.h against what is known without it:
//  - Orocos KDL (ChainDynParam: JntToMass, JntToCoriolis, JntToGravity;
//    ChainIdSolver_RNE) on the same URDF, converted to KDL segments here
//    straight from urdfdom's model (fixed joints as KDL fixed segments, so
//    KDL, not our reader, merges them) on every shipped URDF and on random
//    chains (axes off the frame axes, rpy origins and inertial frames,
//    prismatic joints, fixed links between and after the moving ones);
//  - the paper SCARA's closed form, the consistent reading (model.h);
//  - central differences for the Jet derivatives and for dH/dq.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <urdf_parser/urdf_parser.h>

#include "scaratune/model/model.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"
#include "test_util.h"

namespace scaratune {
namespace rigid_body_dynamics_test {

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);  // m/s², the root frame's −z

std::string RobotPath(const std::string& name) { return std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/" + name; }

const std::vector<std::string> kShippedUrdfs = {"paper_scara.urdf", "scara_flange.urdf", "planar3.urdf",
                                                "ur5_like.urdf"};

// ---- KDL from urdfdom's model (what kdl_parser does, which Debian does not package) ----

KDL::Frame ToKdl(const urdf::Pose& pose) {
  return KDL::Frame(KDL::Rotation::Quaternion(pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w),
                    KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

// KDL wants the inertia about the COM in the link's axes: turn the URDF's
// (given in the <inertial> frame) with KDL's own rotation of an inertia.
KDL::RigidBodyInertia ToKdl(const urdf::InertialSharedPtr& in) {
  if (!in) return KDL::RigidBodyInertia::Zero();
  const KDL::Frame origin = ToKdl(in->origin);
  const KDL::RotationalInertia I(in->ixx, in->iyy, in->izz, in->ixy, in->ixz, in->iyz);
  const KDL::RigidBodyInertia turned = origin.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), I);
  return KDL::RigidBodyInertia(in->mass, origin.p, turned.getRotationalInertia());
}

// One segment per URDF joint from the root to `tip`: the joint's axis through
// its origin in the parent frame, the tip frame at the child link's frame.
KDL::Chain KdlChainFromUrdf(const std::string& xml, const std::string& tip) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw std::runtime_error("urdfdom rejects the test's URDF");
  std::vector<urdf::JointConstSharedPtr> path;
  for (auto link = model->getLink(tip); link->parent_joint; link = model->getLink(link->parent_joint->parent_link_name)) {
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
    chain.addSegment(KDL::Segment(joint->child_link_name, kdl_joint, F, ToKdl(model->getLink(joint->child_link_name)->inertial)));
  }
  return chain;
}

using scaratune_test::ReadText;

struct Dynamics {
  Eigen::MatrixXd M;
  Eigen::VectorXd Cdq, g, tau;  // C(q, q̇) q̇, g(q), τ = M q̈ + C q̇ + g
};

Dynamics Kdl(const KDL::Chain& chain, const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq) {
  const unsigned n = chain.getNrOfJoints();
  const KDL::Vector gravity(kGravity(0), kGravity(1), kGravity(2));
  KDL::ChainDynParam dynamics(chain, gravity);
  KDL::JntArray kq(n), kdq(n), kddq(n), coriolis(n), g(n), tau(n);
  kq.data = q;
  kdq.data = dq;
  kddq.data = ddq;
  KDL::JntSpaceInertiaMatrix H(n);
  EXPECT_EQ(dynamics.JntToMass(kq, H), 0);
  EXPECT_EQ(dynamics.JntToCoriolis(kq, kdq, coriolis), 0);
  EXPECT_EQ(dynamics.JntToGravity(kq, g), 0);
  KDL::ChainIdSolver_RNE rnea(chain, gravity);
  const KDL::Wrenches no_external(chain.getNrOfSegments(), KDL::Wrench::Zero());
  EXPECT_EQ(rnea.CartToJnt(kq, kdq, kddq, no_external, tau), 0);
  return {H.data, coriolis.data, g.data, tau.data};
}

// Ours, through the fixed-size path for n ≤ 7 and the dynamic one above.
template <int kMax>
Dynamics OursWith(const Chain& chain, const Eigen::VectorXd& q_in, const Eigen::VectorXd& dq_in,
                  const Eigen::VectorXd& ddq_in) {
  const JointVector<double, kMax> q = q_in, dq = dq_in, ddq = ddq_in;
  Dynamics out;
  out.M = MassMatrix(chain, q);
  out.Cdq = BiasForces(chain, q, dq, Eigen::Vector3d::Zero());
  out.g = GravityTorques(chain, q, kGravity);
  out.tau = InverseDynamics(chain, q, dq, ddq, kGravity);
  return out;
}

Dynamics Ours(const Chain& chain, const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq) {
  if (chain.dof() <= kMaxFixedDof) return OursWith<kMaxFixedDof>(chain, q, dq, ddq);
  return OursWith<Eigen::Dynamic>(chain, q, dq, ddq);
}

// ‖a − b‖∞ over ‖b‖∞, or over `floor` when b is smaller (a torque that is
// zero in theory, such as g on vertical axes, has only round-off to compare).
double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double floor) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), floor);
}

struct StateSampler {
  explicit StateSampler(unsigned seed) : rng(seed) {}
  std::mt19937 rng;
  Eigen::VectorXd Position(const Chain& chain) {
    Eigen::VectorXd q(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) {
      const bool prismatic = chain.joints[i].type == JointType::kPrismatic;
      q(i) = std::uniform_real_distribution<double>(prismatic ? -0.5 : -M_PI, prismatic ? 0.5 : M_PI)(rng);
    }
    return q;
  }
  Eigen::VectorXd Uniform(int n, double bound) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = std::uniform_real_distribution<double>(-bound, bound)(rng);
    return v;
  }
};

// The largest relative disagreement with KDL over `states` random states of M,
// C q̇, g and τ (floor of the vectors: M's torque at unit acceleration).
double WorstKdlDisagreement(const Chain& chain, const KDL::Chain& kdl, int states, unsigned seed) {
  EXPECT_EQ(static_cast<int>(kdl.getNrOfJoints()), chain.dof());
  StateSampler sampler(seed);
  double worst = 0.0;
  for (int s = 0; s < states; ++s) {
    const Eigen::VectorXd q = sampler.Position(chain), dq = sampler.Uniform(chain.dof(), 2.0),
                          ddq = sampler.Uniform(chain.dof(), 3.0);
    const Dynamics ours = Ours(chain, q, dq, ddq), theirs = Kdl(kdl, q, dq, ddq);
    const double torque_floor = theirs.M.cwiseAbs().maxCoeff();
    worst = std::max({worst, RelativeError(ours.M, theirs.M, 0.0), RelativeError(ours.Cdq, theirs.Cdq, torque_floor),
                      RelativeError(ours.g, theirs.g, torque_floor), RelativeError(ours.tau, theirs.tau, torque_floor)});
  }
  return worst;
}

TEST(RigidBodyDynamicsKdl, EveryShippedUrdfAgreesWithKdl) {
  for (const std::string& name : kShippedUrdfs) {
    SCOPED_TRACE(name);
    const Chain chain = ReadUrdfChain(RobotPath(name));
    const KDL::Chain kdl = KdlChainFromUrdf(ReadText(RobotPath(name)), chain.tip_link);
    EXPECT_LT(WorstKdlDisagreement(chain, kdl, 100, 7), 1e-10);
  }
}

// ---- random chains ----

double Uniform(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

std::string Triple(double a, double b, double c) {
  char text[96];
  std::snprintf(text, sizeof text, "%.17g %.17g %.17g", a, b, c);
  return text;
}

std::string RandomOrigin(std::mt19937& rng, double reach) {
  return "<origin xyz=\"" + Triple(Uniform(rng, -reach, reach), Uniform(rng, -reach, reach), Uniform(rng, -reach, reach)) +
         "\" rpy=\"" + Triple(Uniform(rng, -M_PI, M_PI), Uniform(rng, -M_PI / 2, M_PI / 2), Uniform(rng, -M_PI, M_PI)) +
         "\"/>";
}

// A box's inertia (so the triangle inequality holds) turned by a random
// rotation, so that every product of inertia is non-zero, in a random
// <inertial> frame.
std::string RandomInertial(std::mt19937& rng) {
  const double m = Uniform(rng, 0.3, 3.0);
  const double a = Uniform(rng, 0.05, 0.4), b = Uniform(rng, 0.05, 0.4), c = Uniform(rng, 0.05, 0.4);
  const Eigen::Vector3d principal(m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12);
  const Eigen::Matrix3d Q =
      Eigen::Quaterniond(Eigen::Vector4d::NullaryExpr([&](Eigen::Index) { return Uniform(rng, -1, 1); }))
          .normalized()
          .toRotationMatrix();
  const Eigen::Matrix3d I = Q * principal.asDiagonal() * Q.transpose();
  char text[512];
  std::snprintf(text, sizeof text,
                "<mass value=\"%.17g\"/><inertia ixx=\"%.17g\" ixy=\"%.17g\" ixz=\"%.17g\" iyy=\"%.17g\" "
                "iyz=\"%.17g\" izz=\"%.17g\"/>",
                m, I(0, 0), I(0, 1), I(0, 2), I(1, 1), I(1, 2), I(2, 2));
  return "<inertial>" + RandomOrigin(rng, 0.2) + text + "</inertial>";
}

// `moving` revolute, continuous or prismatic joints with random unit axes,
// a fixed link with mass before some of them, and a fixed tip link with mass.
std::string RandomChainUrdf(unsigned seed, int moving) {
  std::mt19937 rng(seed);
  std::string xml = "<robot name=\"random\"><link name=\"l0\">" + RandomInertial(rng) + "</link>";
  int link = 0;
  const auto add = [&](const std::string& type, const std::string& joint_extra) {
    const std::string parent = "l" + std::to_string(link), child = "l" + std::to_string(++link);
    xml += "<joint name=\"j" + std::to_string(link) + "\" type=\"" + type + "\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/>" + RandomOrigin(rng, 0.4) + joint_extra + "</joint>";
    xml += "<link name=\"" + child + "\">" + RandomInertial(rng) + "</link>";
  };
  for (int k = 0; k < moving; ++k) {
    if (Uniform(rng, 0, 1) < 0.3) add("fixed", "");
    Eigen::Vector3d axis = Eigen::Vector3d::NullaryExpr([&](Eigen::Index) { return Uniform(rng, -1, 1); });
    axis.normalize();
    const std::string axis_xml = "<axis xyz=\"" + Triple(axis(0), axis(1), axis(2)) + "\"/>";
    const double kind = Uniform(rng, 0, 1);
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

TEST(RigidBodyDynamicsKdl, RandomChainsAgreeWithKdl) {
  // Up to 7 joints through the fixed-size path, 8 to 10 through the dynamic one.
  int prismatic = 0, merged = 0;
  for (unsigned seed = 1; seed <= 24; ++seed) {
    const int moving = seed <= 21 ? 1 + static_cast<int>(seed % 7) : 7 + static_cast<int>(seed - 21);
    SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(moving) + " joints");
    const std::string xml = RandomChainUrdf(seed, moving);
    const Chain chain = ParseUrdfChain(xml);
    ASSERT_EQ(chain.dof(), moving);
    for (int i = 0; i < moving; ++i) {
      prismatic += chain.joints[i].type == JointType::kPrismatic;
      merged += static_cast<int>(chain.bodies[i].merged_links.size());
    }
    const KDL::Chain kdl = KdlChainFromUrdf(xml, chain.tip_link);
    EXPECT_LT(WorstKdlDisagreement(chain, kdl, 20, seed), 1e-10);
  }
  // The chains have what they are meant to test.
  EXPECT_GE(prismatic, 20);
  EXPECT_GE(merged, 30);
}

// The comparison can fail: one axis turned round is seen at once.
TEST(RigidBodyDynamicsKdl, AFlippedAxisDisagreesWithKdl) {
  for (const char* name : {"ur5_like.urdf", "planar3.urdf", "paper_scara.urdf"}) {
    SCOPED_TRACE(name);
    Chain chain = ReadUrdfChain(RobotPath(name));
    const KDL::Chain kdl = KdlChainFromUrdf(ReadText(RobotPath(name)), chain.tip_link);
    chain.joints[1].axis = -chain.joints[1].axis;
    EXPECT_GT(WorstKdlDisagreement(chain, kdl, 10, 3), 1e-3);
  }
}

// ---- the paper's SCARA: the consistent reading to round-off ----

TEST(RigidBodyDynamics, PaperScaraUrdfIsTheConsistentReading) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  ASSERT_EQ(chain.dof(), 2);
  StateSampler sampler(11);
  for (int s = 0; s < 500; ++s) {
    const Eigen::Vector2d q = Eigen::Vector2d::NullaryExpr([&](Eigen::Index) { return Uniform(sampler.rng, -2 * M_PI, 2 * M_PI); });
    const Eigen::Vector2d dq = sampler.Uniform(2, 20.0);
    const ModelTerms<double> consistent = EvaluateModel<double>(ModelType::kConsistent, q, dq);
    const JointVector<double> qv = q, dqv = dq;
    // Round-off: entries of M about 0.07 kg·m² through ~20 flops; torques with |q̇|² up to 400.
    const double M_ulps = 16 * std::numeric_limits<double>::epsilon() * 0.1;
    EXPECT_LT((MassMatrix(chain, qv) - consistent.M).cwiseAbs().maxCoeff(), M_ulps);
    const Eigen::Vector2d Cdq = consistent.C * dq;
    EXPECT_LT((BiasForces(chain, qv, dqv, kGravity) - Cdq).cwiseAbs().maxCoeff(), M_ulps * dq.squaredNorm());
    EXPECT_LT(GravityTorques(chain, qv, kGravity).cwiseAbs().maxCoeff(), M_ulps * 9.81);
    EXPECT_LT((dHdq(chain, qv, dqv, kGravity) - consistent.dHdq).cwiseAbs().maxCoeff(), M_ulps * dq.squaredNorm());
  }
}

// ---- Jets against central differences ----

// Fourth-order central difference of f along coordinate k of x, step h:
// error O(h⁴) plus round-off ~ε/h (h = 1e-3: about 1e-12 of f's scale).
template <typename F>
Eigen::MatrixXd Difference(const F& f, const Eigen::VectorXd& x, int k, double h) {
  const auto at = [&](double t) {
    Eigen::VectorXd y = x;
    y(k) += t;
    return Eigen::MatrixXd(f(y));
  };
  return (-at(2 * h) + 8 * at(h) - 8 * at(-h) + at(-2 * h)) / (12 * h);
}

template <int N>
void CheckJetDerivatives(const Chain& chain, unsigned seed) {
  using Jet = ceres::Jet<double, N>;
  const int n = chain.dof();
  ASSERT_EQ(2 * n, N);
  StateSampler sampler(seed);
  for (int s = 0; s < 5; ++s) {
    const Eigen::VectorXd q = sampler.Position(chain), dq = sampler.Uniform(n, 2.0);
    JointVector<Jet> qj(n), dqj(n);
    for (int i = 0; i < n; ++i) {
      qj(i) = Jet(q(i), i);
      dqj(i) = Jet(dq(i), n + i);
    }
    const JointMatrix<Jet> Mj = MassMatrix(chain, qj);
    const JointVector<Jet> bj = BiasForces(chain, qj, dqj, kGravity);
    const auto M_of_q = [&](const Eigen::VectorXd& y) { return MassMatrix(chain, JointVector<double>(y)); };
    const auto b_of_q = [&](const Eigen::VectorXd& y) {
      return BiasForces(chain, JointVector<double>(y), JointVector<double>(dq), kGravity);
    };
    const auto b_of_dq = [&](const Eigen::VectorXd& y) {
      return BiasForces(chain, JointVector<double>(q), JointVector<double>(y), kGravity);
    };
    const double M_scale = M_of_q(q).cwiseAbs().maxCoeff();
    for (int k = 0; k < n; ++k) {
      Eigen::MatrixXd dM(n, n);
      Eigen::VectorXd db_dq(n), db_ddq(n);
      for (int r = 0; r < n; ++r) {
        for (int c = 0; c < n; ++c) dM(r, c) = Mj(r, c).v(k);
        db_dq(r) = bj(r).v(k);
        db_ddq(r) = bj(r).v(n + k);
        const double b = b_of_q(q)(r);
        EXPECT_EQ(bj(r).a, b) << bj(r).a - b;  // the Jet's value is the double run's
      }
      EXPECT_LT(RelativeError(dM, Difference(M_of_q, q, k, 1e-3), M_scale), 1e-9) << "dM/dq" << k;
      EXPECT_LT(RelativeError(db_dq, Difference(b_of_q, q, k, 1e-3), M_scale), 1e-9) << "db/dq" << k;
      EXPECT_LT(RelativeError(db_ddq, Difference(b_of_dq, dq, k, 1e-3), M_scale), 1e-9) << "db/ddq" << k;
    }
  }
}

TEST(RigidBodyDynamics, JetDerivativesMatchCentralDifferences) {
  CheckJetDerivatives<4>(ReadUrdfChain(RobotPath("paper_scara.urdf")), 21);
  CheckJetDerivatives<6>(ReadUrdfChain(RobotPath("planar3.urdf")), 22);
  CheckJetDerivatives<12>(ReadUrdfChain(RobotPath("ur5_like.urdf")), 23);
  CheckJetDerivatives<12>(ParseUrdfChain(RandomChainUrdf(5, 6)), 24);
}

// dH/dq = −∂/∂q (½ q̇ᵀ M(q) q̇) at fixed q̇, plus g(q).
TEST(RigidBodyDynamics, dHdqMatchesDifferencesOfKineticEnergyPlusGravity) {
  std::vector<Chain> chains;
  for (const std::string& name : kShippedUrdfs) chains.push_back(ReadUrdfChain(RobotPath(name)));
  for (unsigned seed = 30; seed < 36; ++seed) chains.push_back(ParseUrdfChain(RandomChainUrdf(seed, 2 + seed % 6)));
  StateSampler sampler(31);
  for (const Chain& chain : chains) {
    SCOPED_TRACE(chain.name + ", " + std::to_string(chain.dof()) + " joints");
    for (int s = 0; s < 10; ++s) {
      const Eigen::VectorXd q = sampler.Position(chain), dq = sampler.Uniform(chain.dof(), 2.0);
      const auto kinetic = [&](const Eigen::VectorXd& y) {
        return Eigen::Matrix<double, 1, 1>(0.5 * dq.dot(MassMatrix(chain, JointVector<double>(y)) * dq));
      };
      Eigen::VectorXd expected = GravityTorques(chain, JointVector<double>(q), kGravity);
      for (int k = 0; k < chain.dof(); ++k) expected(k) -= Difference(kinetic, q, k, 1e-3)(0, 0);
      const Eigen::VectorXd ours = dHdq(chain, JointVector<double>(q), JointVector<double>(dq), kGravity);
      const double torque_floor = MassMatrix(chain, JointVector<double>(q)).cwiseAbs().maxCoeff();
      EXPECT_LT(RelativeError(ours, expected, torque_floor), 1e-9);
    }
  }
}

// A chain cast to Jets carries derivatives with respect to its link parameters.
TEST(RigidBodyDynamics, CastChainGivesDerivativesInLinkParameters) {
  using Jet = ceres::Jet<double, 2>;
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  ChainTpl<Jet> jet_chain = chain.cast<Jet>();
  jet_chain.bodies[1].mass.v(0) = 1.0;    // ∂/∂m_2
  jet_chain.bodies[2].com(0).v(1) = 1.0;  // ∂/∂c_3x
  const Eigen::VectorXd q = (Eigen::VectorXd(3) << 0.3, -0.7, 1.1).finished();
  const Eigen::VectorXd dq = (Eigen::VectorXd(3) << 0.5, 1.5, -2.0).finished();
  const JointVector<Jet> qj = q.cast<Jet>(), dqj = dq.cast<Jet>();
  const Eigen::Vector3d g = kGravity;
  const JointVector<Jet> bj = BiasForces(jet_chain, qj, dqj, g.cast<Jet>());
  const auto bias_with = [&](double dm, double dc) {
    Chain c = chain;
    c.bodies[1].mass += dm;
    c.bodies[2].com(0) += dc;
    return Eigen::VectorXd(BiasForces(c, JointVector<double>(q), JointVector<double>(dq), g));
  };
  const double h = 1e-4;
  const Eigen::VectorXd d_mass = (bias_with(h, 0) - bias_with(-h, 0)) / (2 * h);  // b is linear in m_2
  const Eigen::VectorXd d_com = (-bias_with(0, 2 * h) + 8 * bias_with(0, h) - 8 * bias_with(0, -h) + bias_with(0, -2 * h)) / (12 * h);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(bj(i).v(0), d_mass(i), 1e-9 * d_mass.cwiseAbs().maxCoeff());
    EXPECT_NEAR(bj(i).v(1), d_com(i), 1e-9 * d_com.cwiseAbs().maxCoeff());
  }
}

// ---- one algorithm against another, and the API's checks ----

TEST(RigidBodyDynamics, InverseDynamicsIsMassMatrixTimesAccelerationPlusBias) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  StateSampler sampler(41);
  for (int s = 0; s < 20; ++s) {
    const JointVector<double> q = sampler.Position(chain), dq = sampler.Uniform(6, 2.0), ddq = sampler.Uniform(6, 3.0);
    const JointVector<double> tau = InverseDynamics(chain, q, dq, ddq, kGravity);
    JointMatrix<double> M;
    JointVector<double> bias;
    MassMatrixAndBiasForces(chain, q, dq, kGravity, &M, &bias);
    EXPECT_LT(RelativeError(M * ddq + bias, tau, M.cwiseAbs().maxCoeff()), 1e-13);
    EXPECT_EQ(Eigen::MatrixXd(M), Eigen::MatrixXd(MassMatrix(chain, q)));
    EXPECT_EQ(Eigen::VectorXd(bias), Eigen::VectorXd(BiasForces(chain, q, dq, kGravity)));
    // M is symmetric by construction and positive definite.
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(M).info(), Eigen::Success);
  }
}

TEST(RigidBodyDynamics, DynamicStorageGivesTheFixedSizeResults) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  StateSampler sampler(42);
  const Eigen::VectorXd q = sampler.Position(chain), dq = sampler.Uniform(6, 2.0), ddq = sampler.Uniform(6, 3.0);
  const Dynamics fixed = OursWith<kMaxFixedDof>(chain, q, dq, ddq), dynamic = OursWith<Eigen::Dynamic>(chain, q, dq, ddq);
  EXPECT_LT(RelativeError(dynamic.M, fixed.M, 0.0), 1e-15);
  EXPECT_LT(RelativeError(dynamic.tau, fixed.tau, 0.0), 1e-15);
}

TEST(RigidBodyDynamics, WrongLengthsAndTooLongChainsThrow) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  EXPECT_THROW(MassMatrix(chain, JointVector<double>(JointVector<double>::Zero(5))), std::invalid_argument);
  EXPECT_THROW(BiasForces(chain, JointVector<double>(JointVector<double>::Zero(6)),
                          JointVector<double>(JointVector<double>::Zero(2)), kGravity),
               std::invalid_argument);
  const Chain nine = ParseUrdfChain(RandomChainUrdf(1, 9));
  try {
    MassMatrix(nine, JointVector<double>(JointVector<double>::Zero(7)));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a chain of 9 joints needs Eigen::VectorX"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(MassMatrix(nine, Eigen::VectorXd(Eigen::VectorXd::Zero(9))));
}

}  // namespace rigid_body_dynamics_test
}  // namespace scaratune
