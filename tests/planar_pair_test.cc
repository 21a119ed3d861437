// The planar pair's closed form (model/planar_pair.h):
//  - the paper's SCARA as a URDF has the consistent reading's printed coefficients;
//  - a vertical two-link arm, parallel and opposite axes, against the textbook M(q)
//    and g(q) written here (Spong, Hutchinson, Vidyasagar, §7.4.1);
//  - the closed form's terms against the hand-coded consistent model's;
//  - chains of another shape have none.
#include <cmath>
#include <random>
#include <string>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/model.h"
#include "scaratune/model/planar_pair.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace planar_pair_test {

std::string SourcePath(const std::string& relative) { return std::string(SCARATUNE_SOURCE_DIR) + "/" + relative; }

// Two links in the vertical x–z plane, both joints about `axis2_sign` · ... :
// joint 1 about −y, joint 2 about −y (axis2_sign +1) or +y (−1); q = 0 points
// both links along x. Link i: mass m_i, centre of mass c_i on its x axis,
// inertia I_i about the joint axis direction.
constexpr double kM1 = 1.2, kM2 = 0.8, kL1 = 0.4, kC1 = 0.2, kC2 = 0.15, kI1 = 0.02, kI2 = 0.01, kG = 9.81;

Chain VerticalArm(double axis2_sign) {
  Chain chain;
  chain.name = "vertical2";
  chain.joints.resize(2);
  chain.bodies.resize(2);
  chain.joints[0].name = "shoulder";
  chain.joints[0].axis = Eigen::Vector3d(0.0, -1.0, 0.0);
  chain.joints[1].name = "elbow";
  chain.joints[1].axis = Eigen::Vector3d(0.0, -axis2_sign, 0.0);
  chain.joints[1].origin_translation = Eigen::Vector3d(kL1, 0.0, 0.0);
  const double m[2] = {kM1, kM2}, c[2] = {kC1, kC2}, I[2] = {kI1, kI2};
  for (int i = 0; i < 2; ++i) {
    chain.bodies[i].mass = m[i];
    chain.bodies[i].com = Eigen::Vector3d(c[i], 0.0, 0.0);
    chain.bodies[i].inertia = Eigen::Vector3d(I[i] / 10, I[i], I[i]).asDiagonal();
  }
  return chain;
}

// The textbook terms with θ2 the elbow's angle in the arm's own sense
// (θ2 = σ q2 for an elbow about σ · (−y)).
Eigen::Matrix2d TextbookM(double theta2) {
  const double c2 = std::cos(theta2);
  Eigen::Matrix2d M;
  M(0, 0) = kM1 * kC1 * kC1 + kM2 * (kL1 * kL1 + kC2 * kC2 + 2 * kL1 * kC2 * c2) + kI1 + kI2;
  M(0, 1) = M(1, 0) = kM2 * (kC2 * kC2 + kL1 * kC2 * c2) + kI2;
  M(1, 1) = kM2 * kC2 * kC2 + kI2;
  return M;
}

Eigen::Vector2d TextbookG(double theta1, double theta2) {
  const double g2 = kM2 * kC2 * kG * std::cos(theta1 + theta2);
  return Eigen::Vector2d((kM1 * kC1 + kM2 * kL1) * kG * std::cos(theta1) + g2, g2);
}

TEST(PlanarPair, ThePaperScaraHasTheConsistentReadingsCoefficients) {
  const Chain chain = ReadUrdfChain(SourcePath("data/robots/paper_scara.urdf"));
  const std::optional<PlanarPair> pair = FindPlanarPair(chain, Eigen::Vector3d(0.0, 0.0, -9.81));
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->sigma, 1.0);
  // The printed M: 0.065, 2 x 0.003006 cos q2, -2 x 0.002535 sin q2, 0.02934 (model.h).
  EXPECT_NEAR(pair->theta0, 0.065, 1e-15);
  EXPECT_NEAR(pair->theta2, 0.02934, 1e-15);
  EXPECT_NEAR(pair->theta_c, 0.003006, 1e-15);
  EXPECT_NEAR(pair->theta_s, -0.002535, 1e-15);
  // Vertical axes: gravity along them exerts no joint torque.
  EXPECT_NEAR(std::abs(pair->G1c) + std::abs(pair->G1s) + std::abs(pair->G2c) + std::abs(pair->G2s), 0.0, 1e-15);
}

// The closed form on the consistent reading's coefficients is the hand-coded
// consistent model, on doubles and on Jets (derivatives through q2 and dq).
TEST(PlanarPair, OnTheConsistentCoefficientsItIsTheHandCodedModel) {
  using Jet4 = ceres::Jet<double, 4>;
  PlanarPair pair;
  pair.theta0 = 0.065;
  pair.theta2 = 0.02934;
  pair.theta_c = 0.003006;
  pair.theta_s = -0.002535;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 20; ++k) {
    Vec2<Jet4> q(Jet4(u(rng), 0), Jet4(u(rng), 1)), dq(Jet4(u(rng), 2), Jet4(u(rng), 3));
    const Jet4 s2 = sin(q(1)), c2 = cos(q(1));
    const ModelTerms<Jet4> closed = EvaluatePlanarPairAt(pair, s2, c2, q, dq);
    const ModelTerms<Jet4> hand = EvaluateModelAt(ModelType::kConsistent, s2, c2, dq);
    EXPECT_FALSE(closed.has_gravity);
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(closed.M(i, j).a, hand.M(i, j).a, 1e-16) << "M " << i << j;
        EXPECT_NEAR(closed.C(i, j).a, hand.C(i, j).a, 1e-15) << "C " << i << j;
        for (int d = 0; d < 4; ++d) EXPECT_NEAR(closed.C(i, j).v(d), hand.C(i, j).v(d), 1e-15) << "dC " << i << j;
      }
      EXPECT_NEAR(closed.dHdq(i).a, hand.dHdq(i).a, 1e-15) << "dH/dq " << i;
      for (int d = 0; d < 4; ++d) EXPECT_NEAR(closed.dHdq(i).v(d), hand.dHdq(i).v(d), 1e-15) << "d dH/dq " << i;
    }
  }
}

// A vertical arm (gravity −z in the plane of the links), with the elbow's axis
// along the shoulder's (σ = 1) and opposite it (σ = −1): the closed form against
// the textbook M(q) and g(q), and its C(q, q̇) q̇ against the recursive algorithm.
TEST(PlanarPair, TheVerticalArmMatchesTheTextbookForEitherElbowAxis) {
  const Eigen::Vector3d gravity(0.0, 0.0, -kG);
  for (const double sigma : {1.0, -1.0}) {
    SCOPED_TRACE(sigma);
    const Chain chain = VerticalArm(sigma);
    const std::optional<PlanarPair> pair = FindPlanarPair(chain, gravity);
    ASSERT_TRUE(pair);
    EXPECT_EQ(pair->sigma, sigma);
    EXPECT_TRUE(pair->gravity);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int k = 0; k < 20; ++k) {
      const Vec2<double> q(u(rng), u(rng)), dq(u(rng), u(rng));
      const ModelTerms<double> terms = EvaluatePlanarPairAt(*pair, std::sin(q(1)), std::cos(q(1)), q, dq);
      // The arm's own elbow angle is σ q2; its torque is σ times the textbook's.
      const Eigen::Matrix2d T = Eigen::Vector2d(1.0, sigma).asDiagonal();
      const Eigen::Matrix2d M = T * TextbookM(sigma * q(1)) * T;
      const Eigen::Vector2d g = T * TextbookG(q(0), sigma * q(1));
      EXPECT_LE((terms.M - M).cwiseAbs().maxCoeff(), 1e-14 * M.norm());
      ASSERT_TRUE(terms.has_gravity);
      EXPECT_LE((terms.g - g).cwiseAbs().maxCoeff(), 1e-13 * g.norm() + 1e-14);
      JointVector<double> qj(2), dqj(2);
      qj << q(0), q(1);
      dqj << dq(0), dq(1);
      const JointVector<double> bias = BiasForces(chain, qj, dqj, gravity);
      const Eigen::Vector2d closed = terms.C * dq + terms.g;
      EXPECT_LE((closed - bias.head<2>()).cwiseAbs().maxCoeff(), 1e-13 * bias.norm() + 1e-13);
    }
  }
}

TEST(PlanarPair, ChainsOfAnotherShapeHaveNone) {
  const Eigen::Vector3d gravity(0.0, 0.0, -9.81);
  EXPECT_FALSE(FindPlanarPair(ReadUrdfChain(SourcePath("data/robots/planar3.urdf")), gravity));  // three joints
  EXPECT_FALSE(FindPlanarPair(ReadUrdfChain(SourcePath("data/robots/ur5_like.urdf")), gravity));  // six
  Chain skew = VerticalArm(1.0);
  skew.joints[1].axis = Eigen::Vector3d(0.0, -std::sqrt(0.5), std::sqrt(0.5));  // not parallel
  EXPECT_FALSE(FindPlanarPair(skew, gravity));
  Chain prismatic = VerticalArm(1.0);
  prismatic.joints[1].type = JointType::kPrismatic;
  EXPECT_FALSE(FindPlanarPair(prismatic, gravity));
}

}  // namespace planar_pair_test
}  // namespace scaratune
