// Tests of physical_consistency.h: the log-Cholesky map covers consistent
// bodies and only them (round trip on every shipped URDF's bodies; random θ
// give bodies that Chain::IsValid accepts); the projection of a fit of the
// six-axis arm is a valid chain whose M, C q̇ and g are within 1 % of the
// truth; an estimate no real body can have (a negative inertia about an axis)
// is projected to a valid chain no farther from it, in the estimate's metric,
// than the true robot; a prior that breaks the triangle inequality still
// gives a valid chain.
#include "scaratune/identification/physical_consistency.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "identification_test_util.h"
#include "scaratune/identification/base_parameters.h"
#include "scaratune/identification/least_squares.h"
#include "scaratune/model/regressor.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace physical_consistency_test {

using identification_test::Random;
using identification_test::RobotPath;
using identification_test::ShippedUrdfs;
using identification_test::TrueTorque;
using Vector10 = Eigen::Matrix<double, 10, 1>;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

TEST(LogCholesky, RoundTripsEveryShippedBody) {
  for (const std::string& name : ShippedUrdfs()) {
    const Chain chain = ReadUrdfChain(RobotPath(name));
    const Eigen::VectorXd pi = ChainParameters(chain);
    for (int i = 0; i < chain.dof(); ++i) {
      SCOPED_TRACE(name + " body " + std::to_string(i));
      const Vector10 body = pi.segment<10>(10 * i);
      ASSERT_TRUE(IsPhysicallyConsistent(body));
      const Vector10 theta = LogCholeskyOfInertial(body);
      const Vector10 back = InertialOfLogCholesky<double>(theta.data());
      EXPECT_LT((back - body).cwiseAbs().maxCoeff(), 1e-13 * body.cwiseAbs().maxCoeff());
    }
  }
}

TEST(LogCholesky, AnyThetaIsARealBody) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  Random rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd pi = ChainParameters(chain);
    for (int i = 0; i < chain.dof(); ++i) {
      Vector10 theta;
      for (int k = 0; k < 10; ++k) theta(k) = rng.Uniform(k < 4 ? -3.0 : -0.5, k < 4 ? 1.0 : 0.5);
      pi.segment<10>(10 * i) = InertialOfLogCholesky<double>(theta.data());
      EXPECT_TRUE(IsPhysicallyConsistent(pi.segment<10>(10 * i)));
    }
    std::string error;
    EXPECT_TRUE(WithParameters(chain, pi).IsValid(&error)) << error;
  }
  // And the check says no to what is not: a body whose inertia breaks the triangle inequality.
  Vector10 bad = ChainParameters(chain).segment<10>(0);
  bad(9) = bad(4) + bad(6) + 1.0;  // Izz > Ixx + Iyy about the origin, with c on the z axis
  EXPECT_FALSE(IsPhysicallyConsistent(bad));
}

// The six-axis arm with friction, identified from a noisy random-state log.
struct ArmFit {
  Chain truth;
  BaseParameters base;
  LeastSquaresResult fit;
};

ArmFit FitArm(int samples, double sigma) {
  ArmFit out;
  out.truth = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  for (int j = 0; j < 6; ++j) {
    out.truth.joints[j].damping = j < 3 ? 2.0 : 0.3;
    out.truth.joints[j].friction = j < 3 ? 1.5 : 0.2;
  }
  out.base = FindBaseParameters(out.truth, kGravity);
  Random rng(17);
  IdentificationSamples log;
  log.q.resize(samples, 6);
  log.dq.resize(samples, 6);
  log.ddq.resize(samples, 6);
  log.tau.resize(samples, 6);
  for (int s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = rng.Position(out.truth), dq = rng.Vector(6, 2.0), ddq = rng.Vector(6, 5.0);
    const Eigen::VectorXd tau = TrueTorque(out.truth, kGravity, q, dq, ddq, 0.01);
    log.q.row(s) = q.transpose();
    log.dq.row(s) = dq.transpose();
    log.ddq.row(s) = ddq.transpose();
    for (int j = 0; j < 6; ++j) log.tau(s, j) = tau(j) + sigma * rng.Normal();
  }
  out.fit = FitBaseParameters(out.truth, kGravity, RegressorOptions{}, out.base, log);
  return out;
}

double Mahalanobis(const BaseParameters& base, const LeastSquaresResult& fit, const Eigen::VectorXd& pi) {
  const Eigen::VectorXd e = base.Values(pi) - fit.estimate;
  return std::sqrt(e.dot(fit.information * e));
}

// How many consistent π near the given one fit the estimate better: of 400
// random perturbations of one body at a time (each entry up to 1e-4 of the
// body's scale m, m ℓ, m ℓ²), those that stay consistent (*tried) and lower
// the squared Mahalanobis distance by more than the prior term could trade
// (w² = 1e-6 of a scale²: below 1e-6 for these steps). 0 at the projection's
// result; the test checks that it is not 0 at a point that is not optimal.
int BetterConsistentNeighbours(const Chain& chain, const BaseParameters& base, const LeastSquaresResult& fit,
                               const Eigen::VectorXd& pi, int* tried) {
  const double best = std::pow(Mahalanobis(base, fit, pi), 2);
  Random rng(23);
  int better = 0;
  *tried = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int i = trial % chain.dof();
    Eigen::VectorXd moved = pi;
    const double m = pi(10 * i), l = 0.3;
    for (int k = 0; k < 10; ++k)
      moved(10 * i + k) += 1e-4 * rng.Uniform(-1, 1) * m * (k == 0 ? 1 : (k < 4 ? l : l * l));
    if (!IsPhysicallyConsistent(moved.segment<10>(10 * i))) continue;
    ++*tried;
    better += std::pow(Mahalanobis(base, fit, moved), 2) < best - 1e-6;
  }
  return better;
}

void ExpectNoBetterConsistentNeighbour(const Chain& chain, const BaseParameters& base, const LeastSquaresResult& fit,
                                       const Eigen::VectorXd& pi) {
  int tried = 0;
  EXPECT_EQ(BetterConsistentNeighbours(chain, base, fit, pi, &tried), 0);
  EXPECT_GT(tried, 10);  // bodies on the boundary keep only some directions
}

// sqrt(Σ |a − b|² / Σ |b|²) over the rows (states) of two stacks.
double RelativeRmsError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

TEST(ProjectToPhysical, TheFittedArmIsARealRobotWithTheTruesDynamics) {
  const ArmFit arm = FitArm(2000, 0.05);
  // A vendor's guess as the prior: every mass 30 % heavier, centres of mass 2 cm off.
  Chain prior = arm.truth;
  for (BodyInertia& body : prior.bodies) {
    body.mass *= 1.3;
    body.com += Eigen::Vector3d(0.02, -0.02, 0.02);
  }
  const PhysicallyConsistentParameters consistent = ProjectToPhysical(prior, RegressorOptions{}, arm.base, arm.fit);
  EXPECT_TRUE(consistent.converged);
  ExpectNoBetterConsistentNeighbour(arm.truth, arm.base, arm.fit, consistent.standard);
  std::string error;
  EXPECT_TRUE(consistent.chain.IsValid(&error)) << error;
  // The estimate of a real robot is nearly reachable: within a fraction of its own uncertainty.
  EXPECT_LT(consistent.mahalanobis, 0.1);
  EXPECT_LE(consistent.mahalanobis, Mahalanobis(arm.base, arm.fit, ChainParameters(arm.truth)));
  // M(q), C(q, q̇) q̇ and g(q) within 1 % of the truth (issue 29's bar), RMS over 50 random states.
  Random rng(19);
  const int states = 50;
  Eigen::MatrixXd M(36, states), M0(36, states), c(6, states), c0(6, states), g(6, states), g0(6, states);
  for (int s = 0; s < states; ++s) {
    const JointVector<double> q = rng.Position(arm.truth), dq = rng.Vector(6, 2.0);
    M.col(s) = MassMatrix(consistent.chain, q).reshaped();
    M0.col(s) = MassMatrix(arm.truth, q).reshaped();
    c.col(s) = BiasForces(consistent.chain, q, dq, Eigen::Vector3d::Zero().eval());
    c0.col(s) = BiasForces(arm.truth, q, dq, Eigen::Vector3d::Zero().eval());
    g.col(s) = GravityTorques(consistent.chain, q, kGravity);
    g0.col(s) = GravityTorques(arm.truth, q, kGravity);
  }
  EXPECT_LT(RelativeRmsError(M, M0), 0.01);
  EXPECT_LT(RelativeRmsError(c, c0), 0.01);
  EXPECT_LT(RelativeRmsError(g, g0), 0.01);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(consistent.chain.joints[j].damping, arm.truth.joints[j].damping, 0.05 * arm.truth.joints[j].damping);
    EXPECT_NEAR(consistent.chain.joints[j].friction, arm.truth.joints[j].friction, 0.05 * arm.truth.joints[j].friction);
  }
}

// The paper SCARA's "link2.Izz" (I2 + m2 |c2|², about the elbow) cannot be negative for a real body.
TEST(ProjectToPhysical, AnImpossibleEstimateBecomesTheNearestRealRobot) {
  const Chain truth = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  RegressorOptions inertial_only;
  inertial_only.viscous_friction = inertial_only.coulomb_friction = false;
  const BaseParameters base = FindBaseParameters(truth, kGravity, inertial_only);
  int izz2 = -1;
  for (int k = 0; k < base.rank(); ++k) izz2 = base.names[k] == "link2.Izz" ? k : izz2;
  ASSERT_GE(izz2, 0);
  LeastSquaresResult fit;
  fit.estimate = base.Values(ChainParameters(truth, inertial_only));
  fit.estimate(izz2) = -0.01;
  fit.information = Eigen::MatrixXd::Identity(4, 4) * 1e8;  // se 1e-4 on each
  const PhysicallyConsistentParameters consistent = ProjectToPhysical(truth, inertial_only, base, fit);
  std::string error;
  EXPECT_TRUE(consistent.chain.IsValid(&error)) << error;
  EXPECT_GE(consistent.base(izz2), 0.0);
  // Near the boundary, not back at the truth (0.02934): the closest reachable value.
  EXPECT_LT(consistent.base(izz2), 1e-3);
  const Eigen::VectorXd e = base.Values(ChainParameters(truth, inertial_only)) - fit.estimate;
  EXPECT_LT(consistent.mahalanobis, std::sqrt(e.dot(fit.information * e)));
  EXPECT_GE(consistent.mahalanobis, 0.01 / 1e-4);  // link2.Izz ≥ 0 is 0.01 from −0.01, 100 se
  EXPECT_TRUE(consistent.converged);
  ExpectNoBetterConsistentNeighbour(truth, base, fit, consistent.standard);
  // The neighbour check can fail: at the truth, which is consistent but not the nearest, it does.
  int tried = 0;
  EXPECT_GT(BetterConsistentNeighbours(truth, base, fit, ChainParameters(truth, inertial_only), &tried), 0);
}

TEST(ProjectToPhysical, AnInconsistentPriorStillGivesARealRobot) {
  const ArmFit arm = FitArm(500, 0.05);
  Chain prior = arm.truth;
  prior.bodies[2].inertia(2, 2) = prior.bodies[2].inertia(0, 0) + prior.bodies[2].inertia(1, 1) + 0.5;
  std::string error;
  ASSERT_FALSE(prior.IsValid(&error));
  const PhysicallyConsistentParameters consistent = ProjectToPhysical(prior, RegressorOptions{}, arm.base, arm.fit);
  EXPECT_TRUE(consistent.chain.IsValid(&error)) << error;
  EXPECT_TRUE(consistent.converged);
  // 500 samples leave the small wrist's estimate a little outside what a real body can
  // have: the result is the nearest real robot, no farther than the true one.
  EXPECT_LE(consistent.mahalanobis, Mahalanobis(arm.base, arm.fit, ChainParameters(arm.truth)));
  ExpectNoBetterConsistentNeighbour(arm.truth, arm.base, arm.fit, consistent.standard);
}

TEST(ProjectToPhysical, BadOptionsAndSizesThrow) {
  const ArmFit arm = FitArm(200, 0.05);
  PhysicalConsistencyOptions options;
  options.prior_weight = 0.0;
  EXPECT_THROW(ProjectToPhysical(arm.truth, RegressorOptions{}, arm.base, arm.fit, options), std::invalid_argument);
  RegressorOptions inertial_only;
  inertial_only.viscous_friction = inertial_only.coulomb_friction = false;
  EXPECT_THROW(ProjectToPhysical(arm.truth, inertial_only, arm.base, arm.fit), std::invalid_argument);
}

}  // namespace physical_consistency_test
}  // namespace scaratune
