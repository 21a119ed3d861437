// Tests of base_parameters.h against what is known without it:
//  - the paper SCARA's base set spans exactly the paper's four printed
//    coefficients (data/robots/README.md), and the base parameters' values
//    on paper_scara.urdf give the printed numbers;
//  - a planar arm with gravity in its plane has 3 n base inertial parameters
//    (Khalil & Dombre, "Modeling, identification and control of robots",
//    2002, §12.3: Izz, mx, my of each link, regrouped);
//  - on every robot, the rank is the numerical rank of the regressor by SVD
//    (another algorithm), and Y π = Y_b K π at states the QR never saw, for
//    random π (so K holds for every robot of that geometry, not one).
#include "scaratune/identification/base_parameters.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "identification_test_util.h"
#include "scaratune/model/model.h"
#include "scaratune/model/regressor.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace base_parameters_test {

using identification_test::Random;
using identification_test::RandomChainUrdf;
using identification_test::RobotPath;
using identification_test::ShippedUrdfs;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

RegressorOptions InertialOnly() {
  RegressorOptions options;
  options.viscous_friction = options.coulomb_friction = false;
  return options;
}

int Index(const BaseParameters& base, const std::string& name) {
  const auto it = std::find(base.standard_names.begin(), base.standard_names.end(), name);
  EXPECT_NE(it, base.standard_names.end()) << name;
  return static_cast<int>(it - base.standard_names.begin());
}

// The regressor at `states` new random states, stacked (seed apart from FindBaseParameters').
Eigen::MatrixXd StackedRegressor(const Chain& chain, const RegressorOptions& options, int states, unsigned seed) {
  Random rng(seed);
  const int n = chain.dof();
  Eigen::MatrixXd W(states * n, StandardParameterCount(n, options));
  for (int s = 0; s < states; ++s) {
    const Eigen::VectorXd q = rng.Position(chain), dq = rng.Vector(n, 2.0), ddq = rng.Vector(n, 5.0);
    if (n <= kMaxFixedDof) {
      W.middleRows(s * n, n) = JointTorqueRegressor<double, kMaxFixedDof>(chain, q, dq, ddq, kGravity, options);
    } else {
      W.middleRows(s * n, n) = JointTorqueRegressor<double, Eigen::Dynamic>(chain, q, dq, ddq, kGravity, options);
    }
  }
  return W;
}

Eigen::MatrixXd IndependentColumns(const Eigen::MatrixXd& W, const BaseParameters& base) {
  Eigen::MatrixXd Wb(W.rows(), base.rank());
  for (int k = 0; k < base.rank(); ++k) Wb.col(k) = W.col(base.independent[k]);
  return Wb;
}

// Rank by SVD: singular values above 1e-9 of the largest.
int SvdRank(const Eigen::MatrixXd& W) {
  const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(W).singularValues();
  return static_cast<int>((s.array() > 1e-9 * s(0)).count());
}

// max |W π − W_b K π| / max |W π| over random π (each entry of the order of the chain's own).
double WorstPredictionError(const Eigen::MatrixXd& W, const BaseParameters& base, const Eigen::VectorXd& pi0,
                            unsigned seed) {
  Random rng(seed);
  const Eigen::MatrixXd Wb = IndependentColumns(W, base);
  double worst = 0.0;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd pi = pi0;
    for (Eigen::Index k = 0; k < pi.size(); ++k) pi(k) = pi0(k) * rng.Uniform(0.5, 1.5) + rng.Uniform(-0.01, 0.01);
    const Eigen::VectorXd tau = W * pi;
    worst = std::max(worst, (tau - Wb * base.Values(pi)).cwiseAbs().maxCoeff() / tau.cwiseAbs().maxCoeff());
  }
  return worst;
}

// ---- the paper's SCARA ----

// The paper's four printed coefficients as functionals of the standard
// parameters (inertias about the body frames' origins, the joint axes):
// 0.065 = Izz1 + m2 l1² + Izz2, 0.003006 = l1 mx2, 0.002535 = l1 my2, 0.02934 = Izz2.
Eigen::MatrixXd PrintedCoefficientFunctionals(const BaseParameters& base, double l1) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, static_cast<Eigen::Index>(base.standard_names.size()));
  A(0, Index(base, "link1.Izz")) = 1.0;
  A(0, Index(base, "link2.m")) = l1 * l1;
  A(0, Index(base, "link2.Izz")) = 1.0;
  A(1, Index(base, "link2.mx")) = l1;
  A(2, Index(base, "link2.my")) = l1;
  A(3, Index(base, "link2.Izz")) = 1.0;
  return A;
}

TEST(BaseParameters, PaperScaraHasThePrintedCoefficientsAsItsBase) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  const double l1 = chain.joints[1].origin_translation.norm();  // the first link's length, from the URDF
  ASSERT_NEAR(l1, 0.2, 1e-15);
  const BaseParameters base = FindBaseParameters(chain, kGravity, InertialOnly());
  ASSERT_EQ(base.rank(), 4);
  // Each printed coefficient is a combination of the base parameters, a_k = Kᵀ x_k ...
  const Eigen::MatrixXd A = PrintedCoefficientFunctionals(base, l1);
  const Eigen::MatrixXd X = base.K.transpose().colPivHouseholderQr().solve(A.transpose());  // r × 4
  EXPECT_LT((base.K.transpose() * X - A.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  // ... and the four span them all (X invertible): the same identifiable set.
  EXPECT_EQ(Eigen::FullPivLU<Eigen::MatrixXd>(X).rank(), 4);
  // The base parameters' values on the URDF give the printed numbers.
  const Eigen::VectorXd beta = base.Values(ChainParameters(chain, InertialOnly()));
  const Eigen::Vector4d printed(0.065, 0.003006, 0.002535, 0.02934);
  EXPECT_LT((X.transpose() * beta - printed).cwiseAbs().maxCoeff(), 1e-15);
  // The names say the combinations.
  std::vector<std::string> names = base.names;
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"link1.Izz + 0.04·link2.m", "link2.Izz", "link2.mx", "link2.my"}));
  EXPECT_LT(base.largest_dependent, 1e-14);
  EXPECT_GT(base.smallest_independent, 1e-3);
}

// The base regressor times the URDF's base parameters is the paper's consistent model.
TEST(BaseParameters, PaperScaraBaseRegressorIsTheConsistentModel) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  const BaseParameters base = FindBaseParameters(chain, kGravity, InertialOnly());
  const Eigen::VectorXd beta = base.Values(ChainParameters(chain, InertialOnly()));
  Random rng(12);
  for (int s = 0; s < 50; ++s) {
    const Eigen::Vector2d q = rng.Vector(2, M_PI), dq = rng.Vector(2, 3.0), ddq = rng.Vector(2, 5.0);
    const ModelTerms<double> paper = EvaluateModel<double>(ModelType::kConsistent, q, dq);
    const Eigen::Vector2d tau = paper.M * ddq + paper.C * dq;
    const Eigen::MatrixXd Y = JointTorqueRegressor<double, kMaxFixedDof>(
        chain, Eigen::VectorXd(q), Eigen::VectorXd(dq), Eigen::VectorXd(ddq), kGravity, InertialOnly());
    EXPECT_LT((IndependentColumns(Y, base) * beta - tau).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(BaseParameters, PaperScaraWarnsOfWhatItCannotIdentify) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  const BaseParameters base = FindBaseParameters(chain, kGravity, InertialOnly());
  EXPECT_TRUE(base.Identifiable(Index(base, "link2.mx")));
  EXPECT_TRUE(base.Identifiable(Index(base, "link2.Izz")));
  EXPECT_FALSE(base.Identifiable(Index(base, "link1.Izz")));  // only with m2 l1²
  EXPECT_FALSE(base.Identifiable(Index(base, "link2.m")));
  EXPECT_FALSE(base.Identifiable(Index(base, "link1.mx")));  // no gravity about vertical axes
  const std::vector<std::string> warnings = base.Warnings();
  EXPECT_EQ(warnings.size(), 17u);  // all but link2's mx, my and Izz
  const auto has = [&](const std::string& text) {
    return std::find(warnings.begin(), warnings.end(), text) != warnings.end();
  };
  EXPECT_TRUE(has("'link2.m' is not identifiable: it enters only through 'link1.Izz + 0.04·link2.m'"));
  EXPECT_TRUE(has("'link1.Ixx' is not identifiable: it has no effect on the joint torques"));
  EXPECT_TRUE(has("'link1.mx' is not identifiable: it has no effect on the joint torques"));
}

TEST(BaseParameters, FrictionIsIdentifiedJointByJoint) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  EXPECT_EQ(base.rank(), 8);
  for (const char* name : {"joint1.Fv", "joint2.Fv", "joint1.Fc", "joint2.Fc"}) {
    EXPECT_TRUE(base.Identifiable(Index(base, name))) << name;
  }
}

// Requested parameters only: with link 1 known, m2 is identifiable through m2 l1².
TEST(BaseParameters, KnownParametersLeaveTheirColumns) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  BaseParameterOptions options;
  for (int k = 10; k < 20; ++k) options.unknowns.push_back(k);  // link2's ten
  const BaseParameters base = FindBaseParameters(chain, kGravity, InertialOnly(), options);
  EXPECT_EQ(base.rank(), 4);
  EXPECT_TRUE(base.Identifiable(Index(base, "link2.m")));
  EXPECT_EQ(base.K.leftCols(10).cwiseAbs().maxCoeff(), 0.0);
  for (const std::string& warning : base.Warnings()) EXPECT_EQ(warning.find("'link1."), std::string::npos) << warning;
}

// ---- every robot ----

TEST(BaseParameters, PlanarArmWithGravityHasThreePerLink) {
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  EXPECT_EQ(FindBaseParameters(chain, kGravity, InertialOnly()).rank(), 9);
  EXPECT_EQ(FindBaseParameters(chain, kGravity).rank(), 15);  // and Fv, Fc per joint
  // Without gravity the first link's mx, my act on nothing (3 n − 2, as the SCARA's 4).
  EXPECT_EQ(FindBaseParameters(chain, Eigen::Vector3d::Zero(), InertialOnly()).rank(), 7);
}

TEST(BaseParameters, RankIsTheSvdRankAndKPredictsEveryRobot) {
  std::vector<Chain> chains;
  for (const std::string& name : ShippedUrdfs()) chains.push_back(ReadUrdfChain(RobotPath(name)));
  chains.push_back(ParseUrdfChain(RandomChainUrdf(3, 5)));
  chains.push_back(ParseUrdfChain(RandomChainUrdf(4, 7)));
  for (const Chain& chain : chains) {
    SCOPED_TRACE(chain.name + " (" + std::to_string(chain.dof()) + " joints)");
    const BaseParameters base = FindBaseParameters(chain, kGravity);
    const Eigen::MatrixXd W = StackedRegressor(chain, RegressorOptions{}, 200, 77);
    EXPECT_EQ(base.rank(), SvdRank(W));
    EXPECT_LT(WorstPredictionError(W, base, ChainParameters(chain), 5), 1e-10);
    EXPECT_LT(base.largest_dependent, 1e-12);  // a clear gap either side of the tolerance 1e-9
    EXPECT_GT(base.smallest_independent, 1e-6);
    // The names are K's rows: as many terms as non-zero entries, the independent one first.
    for (int k = 0; k < base.rank(); ++k) {
      const int members = static_cast<int>((base.K.row(k).array() != 0.0).count());
      const std::string& name = base.names[k];
      int terms = 1;
      for (std::size_t at = 0; (at = name.find_first_of("+-", at)) != std::string::npos; ++at) {
        terms += at > 0 && name[at - 1] == ' ' && at + 1 < name.size() && name[at + 1] == ' ';
      }
      EXPECT_EQ(terms, members) << name;
      EXPECT_EQ(name.rfind(base.standard_names[base.independent[k]], 0), 0u) << name;
    }
  }
}

// The prediction check can fail: one entry of K off by 1 % is seen.
TEST(BaseParameters, AWrongCombinationMispredicts) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  BaseParameters base = FindBaseParameters(chain, kGravity);
  const Eigen::MatrixXd W = StackedRegressor(chain, RegressorOptions{}, 100, 78);
  ASSERT_LT(WorstPredictionError(W, base, ChainParameters(chain), 5), 1e-10);
  Eigen::Index row = 0, column = 0;
  for (int d : base.dependent) {
    if (base.K.col(d).cwiseAbs().maxCoeff() > 0.0) {
      base.K.col(d).cwiseAbs().maxCoeff(&row);
      column = d;
      break;
    }
  }
  base.K(row, column) *= 1.01;
  EXPECT_GT(WorstPredictionError(W, base, ChainParameters(chain), 5), 1e-6);
}

TEST(BaseParameters, BadOptionsAndIndicesThrow) {
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  BaseParameterOptions options;
  options.rank_tolerance = 0.0;
  EXPECT_THROW(FindBaseParameters(chain, kGravity, {}, options), std::invalid_argument);
  options = BaseParameterOptions{};
  options.unknowns = {0, 99};
  EXPECT_THROW(FindBaseParameters(chain, kGravity, {}, options), std::invalid_argument);
}

}  // namespace base_parameters_test
}  // namespace scaratune
