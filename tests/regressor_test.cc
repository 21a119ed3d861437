// Tests of regressor.h against what is known without it: Y π equals our RNEA
// (InverseDynamics) and Orocos KDL's ChainIdSolver_RNE at random states, with
// gravity, on every shipped URDF and on random chains (prismatic joints,
// merged links, axes off the frame axes); the friction columns are the
// plant's law; ChainParameters and WithParameters invert each other; the
// Jet regressor's derivatives are central differences of the double one.
#include "scaratune/model/regressor.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "identification_test_util.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace regressor_test {

using identification_test::KdlChainFromUrdf;
using identification_test::KdlInverseDynamics;
using identification_test::Random;
using identification_test::RandomChainUrdf;
using identification_test::ReadText;
using identification_test::RobotPath;
using identification_test::ShippedUrdfs;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

Eigen::MatrixXd Regressor(const Chain& chain, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                          const Eigen::VectorXd& ddq, const RegressorOptions& options = {}) {
  if (chain.dof() <= kMaxFixedDof) {
    return JointTorqueRegressor<double, kMaxFixedDof>(chain, q, dq, ddq, kGravity, options);
  }
  return JointTorqueRegressor<double, Eigen::Dynamic>(chain, q, dq, ddq, kGravity, options);
}

Eigen::VectorXd Rnea(const Chain& chain, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                     const Eigen::VectorXd& ddq) {
  if (chain.dof() <= kMaxFixedDof) {
    return InverseDynamics(chain, JointVector<double>(q), JointVector<double>(dq), JointVector<double>(ddq), kGravity);
  }
  using V = JointVector<double, Eigen::Dynamic>;
  return InverseDynamics(chain, V(q), V(dq), V(ddq), kGravity);
}

// The largest |Y π − τ| over |τ|'s scale (M's largest entry: the torque of a
// unit acceleration, as the KDL tests of rigid_body_dynamics_test.cc) for our
// RNEA and KDL's, inertial columns only.
struct Disagreement {
  double rnea = 0.0, kdl = 0.0;
};

Disagreement WorstDisagreement(const Chain& chain, const KDL::Chain& kdl, int states, unsigned seed) {
  RegressorOptions inertial_only;
  inertial_only.viscous_friction = inertial_only.coulomb_friction = false;
  const Eigen::VectorXd pi = ChainParameters(chain, inertial_only);
  Random rng(seed);
  Disagreement worst;
  for (int s = 0; s < states; ++s) {
    const Eigen::VectorXd q = rng.Position(chain), dq = rng.Vector(chain.dof(), 2.0),
                          ddq = rng.Vector(chain.dof(), 3.0);
    const Eigen::VectorXd ours = Regressor(chain, q, dq, ddq, inertial_only) * pi;
    const Eigen::VectorXd rnea = Rnea(chain, q, dq, ddq);
    const Eigen::VectorXd theirs = KdlInverseDynamics(kdl, kGravity, q, dq, ddq);
    const Eigen::MatrixXd M = MassMatrix(chain, JointVector<double, Eigen::Dynamic>(q));
    const double scale = std::max({M.cwiseAbs().maxCoeff(), rnea.cwiseAbs().maxCoeff()});
    worst.rnea = std::max(worst.rnea, (ours - rnea).cwiseAbs().maxCoeff() / scale);
    worst.kdl = std::max(worst.kdl, (ours - theirs).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

TEST(Regressor, EveryShippedUrdfAgreesWithRneaAndKdl) {
  for (const std::string& name : ShippedUrdfs()) {
    SCOPED_TRACE(name);
    const Chain chain = ReadUrdfChain(RobotPath(name));
    const KDL::Chain kdl = KdlChainFromUrdf(ReadText(RobotPath(name)), chain.tip_link);
    const Disagreement worst = WorstDisagreement(chain, kdl, 100, 3);
    EXPECT_LT(worst.rnea, 1e-10);
    EXPECT_LT(worst.kdl, 1e-10);
  }
}

TEST(Regressor, RandomChainsAgreeWithRneaAndKdl) {
  // Up to 7 joints through the fixed-size path, 8 and 9 through the dynamic one.
  int prismatic = 0, merged = 0;
  for (unsigned seed = 1; seed <= 16; ++seed) {
    const int moving = seed <= 14 ? 1 + static_cast<int>(seed % 7) : static_cast<int>(seed) - 7;
    SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(moving) + " joints");
    const std::string xml = RandomChainUrdf(seed, moving);
    const Chain chain = ParseUrdfChain(xml);
    ASSERT_EQ(chain.dof(), moving);
    for (int i = 0; i < moving; ++i) {
      prismatic += chain.joints[i].type == JointType::kPrismatic;
      merged += static_cast<int>(chain.bodies[i].merged_links.size());
    }
    const Disagreement worst = WorstDisagreement(chain, KdlChainFromUrdf(xml, chain.tip_link), 20, seed);
    EXPECT_LT(worst.rnea, 1e-10);
    EXPECT_LT(worst.kdl, 1e-10);
  }
  EXPECT_GE(prismatic, 10);  // the chains have what they are meant to test
  EXPECT_GE(merged, 10);
}

// Gravity acts through the mass and first-moment columns only: Y at rest
// times π is g(q), and the inertia columns are zero there.
TEST(Regressor, AtRestItIsTheGravityTorque) {
  for (const char* name : {"planar3.urdf", "ur5_like.urdf"}) {
    SCOPED_TRACE(name);
    const Chain chain = ReadUrdfChain(RobotPath(name));
    Random rng(5);
    const int n = chain.dof();
    for (int s = 0; s < 10; ++s) {
      const Eigen::VectorXd q = rng.Position(chain), zero = Eigen::VectorXd::Zero(n);
      const Eigen::MatrixXd Y = Regressor(chain, q, zero, zero);
      const Eigen::VectorXd g = GravityTorques(chain, JointVector<double>(q), kGravity);
      EXPECT_LT((Y * ChainParameters(chain) - g).cwiseAbs().maxCoeff(), 1e-12 * g.cwiseAbs().maxCoeff());
      for (int i = 0; i < n; ++i) EXPECT_EQ(Y.block(0, 10 * i + 4, n, 6).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_GT(Y.leftCols(10 * n).cwiseAbs().maxCoeff(), 1.0);  // gravity's columns are there
    }
  }
}

// The friction columns are the plant's law Fv q̇ + Fc tanh(q̇ / v_s) (model.h PlantAcceleration).
TEST(Regressor, FrictionColumnsAreThePlantsLaw) {
  Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  const double Fv[3] = {0.3, 0.2, 0.1}, Fc[3] = {0.5, 0.4, 0.05};
  for (int j = 0; j < 3; ++j) {
    chain.joints[j].damping = Fv[j];
    chain.joints[j].friction = Fc[j];
  }
  RegressorOptions options;
  options.coulomb_velocity = 0.02;
  ASSERT_EQ(StandardParameterCount(3, options), 36);
  const std::vector<std::string> names = StandardParameterNames(chain, options);
  EXPECT_EQ(names[0], "upper_link.m");
  EXPECT_EQ(names[29], "end_link.Izz");
  EXPECT_EQ(names[30], "shoulder.Fv");
  EXPECT_EQ(names[35], "wrist.Fc");
  const Eigen::VectorXd pi = ChainParameters(chain, options);
  EXPECT_EQ(pi(31), 0.2);
  EXPECT_EQ(pi(35), 0.05);
  Random rng(6);
  for (int s = 0; s < 20; ++s) {
    const Eigen::VectorXd q = rng.Position(chain), dq = rng.Vector(3, 0.05), ddq = rng.Vector(3, 3.0);
    Eigen::VectorXd expected = Rnea(chain, q, dq, ddq);
    for (int j = 0; j < 3; ++j) expected(j) += Fv[j] * dq(j) + Fc[j] * std::tanh(dq(j) / 0.02);
    EXPECT_LT((Regressor(chain, q, dq, ddq, options) * pi - expected).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Regressor, ChainParametersAndWithParametersInvertEachOther) {
  for (const std::string& name : ShippedUrdfs()) {
    SCOPED_TRACE(name);
    const Chain chain = ReadUrdfChain(RobotPath(name));
    const Eigen::VectorXd pi = ChainParameters(chain);
    const Chain back = WithParameters(chain, pi);
    for (int i = 0; i < chain.dof(); ++i) {
      EXPECT_NEAR(back.bodies[i].mass, chain.bodies[i].mass, 1e-15);
      EXPECT_LT((back.bodies[i].com - chain.bodies[i].com).cwiseAbs().maxCoeff(), 1e-15);
      EXPECT_LT((back.bodies[i].inertia - chain.bodies[i].inertia).cwiseAbs().maxCoeff(), 1e-14);
    }
    EXPECT_LT((ChainParameters(back) - pi).cwiseAbs().maxCoeff(), 1e-14);
  }
  // The paper SCARA's second body: h = m c, Izz about the elbow = I2 + m2 |c2|² = 0.02934.
  const Eigen::VectorXd pi = ChainParameters(ReadUrdfChain(RobotPath("paper_scara.urdf")));
  EXPECT_NEAR(pi(10), 0.6, 1e-15);
  EXPECT_NEAR(pi(11), 0.6 * 0.02505, 1e-15);
  EXPECT_NEAR(pi(12), 0.6 * 0.021125, 1e-15);
  EXPECT_NEAR(pi(19), 0.02934, 1e-15);
  EXPECT_NEAR(pi(9), 0.00356 + 1.0 * 0.09 * 0.09, 1e-15);  // I1 + m1 lc1²
}

TEST(Regressor, WithParametersRefusesANonPositiveMass) {
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  Eigen::VectorXd pi = ChainParameters(chain);
  pi(10) = 0.0;
  try {
    WithParameters(chain, pi);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("link 'middle_link'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(WithParameters(chain, Eigen::VectorXd(pi.head(20))), std::invalid_argument);
}

TEST(Regressor, BadSizesThrow) {
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  const JointVector<double> q3 = Eigen::Vector3d::Zero(), q2 = Eigen::Vector2d::Zero();
  EXPECT_THROW(JointTorqueRegressor(chain, q3, q3, q2, kGravity), std::invalid_argument);
  Eigen::MatrixXd Y(3, 30);  // the default options have 36 columns
  EXPECT_THROW(JointTorqueRegressor(chain, q3, q3, q3, kGravity, RegressorOptions{}, &Y), std::invalid_argument);
  RegressorOptions bad;
  bad.coulomb_velocity = 0.0;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("coulomb_velocity"), std::string::npos);
}

// With a Jet state the regressor carries ∂Y/∂q, checked against central differences.
TEST(Regressor, JetDerivativesMatchCentralDifferences) {
  using Jet = ceres::Jet<double, 6>;
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  Random rng(8);
  const Eigen::VectorXd q = rng.Position(chain), dq = rng.Vector(6, 2.0), ddq = rng.Vector(6, 3.0);
  JointVector<Jet> qj(6), dqj(6), ddqj(6);
  for (int i = 0; i < 6; ++i) {
    qj(i) = Jet(q(i), i);
    dqj(i) = Jet(dq(i));
    ddqj(i) = Jet(ddq(i));
  }
  const RegressorMatrix<Jet> Yj = JointTorqueRegressor(chain, qj, dqj, ddqj, kGravity);
  const Eigen::MatrixXd Y = Regressor(chain, q, dq, ddq);
  const double h = 1e-4;
  for (int k = 0; k < 6; ++k) {
    Eigen::VectorXd up = q, down = q;
    up(k) += h;
    down(k) -= h;
    const Eigen::MatrixXd difference = (Regressor(chain, up, dq, ddq) - Regressor(chain, down, dq, ddq)) / (2 * h);
    double worst = 0.0;
    for (int r = 0; r < Y.rows(); ++r) {
      for (int c = 0; c < Y.cols(); ++c) {
        EXPECT_EQ(Yj(r, c).a, Y(r, c));
        worst = std::max(worst, std::abs(Yj(r, c).v(k) - difference(r, c)));
      }
    }
    EXPECT_LT(worst, 1e-6 * Y.cwiseAbs().maxCoeff()) << "dY/dq" << k;  // O(h²) of the difference
  }
}

}  // namespace regressor_test
}  // namespace scaratune
