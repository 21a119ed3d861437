// Tests of the n-joint laws (chain_laws.h) against what is known without them:
//  - two forms of one law: on data/robots/paper_scara.urdf, the 2-joint laws of
//    controllers.h with the consistent model (their own closed-form M and C);
//  - gravity compensation: on planar3.urdf at rest on the target, each law's
//    torque is the g(q) of the arm's potential energy, written out here from the
//    URDF's numbers, and the plant's acceleration is zero;
//  - backstepping's error dynamics: with a perfect model, M q̈ + C q̇ + g = τ_BS
//    gives q̈ = −K2 e2 + ẋ2d, so per joint ė2 = −k2 e2 and ė1 = −k1 e1 + e2
//    (e2 = ė1 + k1 e1), i.e. ë1 + (k1 + k2) ė1 + k1 k2 e1 = 0, whose closed form
//    an RK4 run on the six-axis arm (plant from InverseDynamics and an Eigen LU,
//    not the laws' code) must follow;
//  - Jet derivatives with respect to every gain (and the state) against central
//    differences;
//  - Md from its upper triangle, its positive definiteness against eigenvalues,
//    and IsValid's rules.
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <type_traits>

#include <Eigen/Dense>
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/chain_laws.h"
#include "scaratune/model/controllers.h"
#include "scaratune/model/model.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace chain_laws_test {

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);  // m/s², the root frame's −z

std::string RobotPath(const std::string& name) { return std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/" + name; }

struct Sampler {
  explicit Sampler(unsigned seed) : rng(seed) {}
  std::mt19937 rng;
  double Uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  double LogUniform(double lo, double hi) { return std::exp(Uniform(std::log(lo), std::log(hi))); }
  JointVector<double> Vector(int n, double lo, double hi) {
    JointVector<double> v(n);
    for (int i = 0; i < n; ++i) v(i) = Uniform(lo, hi);
    return v;
  }
  JointVector<double> LogVector(int n, double lo, double hi) {
    JointVector<double> v(n);
    for (int i = 0; i < n; ++i) v(i) = LogUniform(lo, hi);
    return v;
  }
};

// The upper triangle of a symmetric matrix, row by row (the layout of `a`).
MdEntries<double> UpperTriangle(const Eigen::MatrixXd& m) {
  const int n = static_cast<int>(m.rows());
  MdEntries<double> a(MdEntryCount(n));
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) a(k++) = m(i, j);
  }
  return a;
}

// A random symmetric positive definite Md of scale about `scale`, condition
// number at most about 20 (B Bᵀ with B = 1 + 0.4·noise).
Eigen::MatrixXd RandomMd(Sampler& s, int n, double scale) {
  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) += 0.4 / std::sqrt(double(n)) * s.Uniform(-1, 1);
  }
  return scale * B * B.transpose();
}

ChainControllerParams<double> RandomChainGains(Sampler& s, int n, ControllerType type) {
  ChainControllerParams<double> c;
  c.type = type;
  c.backstepping.k1 = s.LogVector(n, 0.5, 2e3);
  c.backstepping.k2 = s.LogVector(n, 0.5, 2e5);
  c.pch.KP = s.LogVector(n, 1.0, 1e6);
  c.pch.KD = s.LogVector(n, 1e-2, 1e5);
  c.pch.a = UpperTriangle(RandomMd(s, n, s.LogUniform(1e-4, 1.0)));
  c.T_C = s.LogUniform(0.01, 1.0);
  c.t1 = s.Uniform(0.0, 0.01);
  return c;
}

ChainControllerInput<double> RandomInput(Sampler& s, int n) {
  ChainControllerInput<double> in;
  in.q = s.Vector(n, -3, 3);
  in.dq = s.Vector(n, -10, 10);
  in.ref.qd = s.Vector(n, -3, 3);
  in.ref.dqd = s.Vector(n, -5, 5);
  in.ref.ddqd = s.Vector(n, -20, 20);
  return in;
}

ControllerInput<double> TwoJoint(const ChainControllerInput<double>& in) {
  ControllerInput<double> out;
  out.q = in.q;
  out.dq = in.dq;
  out.ref.qd = in.ref.qd;
  out.ref.dqd = in.ref.dqd;
  out.ref.ddqd = in.ref.ddqd;
  return out;
}

std::string Shown(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}

// ---- Md from its upper triangle, positive definiteness, the rules ----

TEST(ChainLaws, MdIsTheUpperTriangleRowByRow) {
  ChainPchGains<double> g;
  g.a.resize(6);
  g.a << 1, 2, 3, 4, 5, 6;
  Eigen::Matrix3d expected;
  expected << 1, 2, 3,  //
      2, 4, 5,          //
      3, 5, 6;
  EXPECT_EQ(Eigen::MatrixXd(g.Md()), Eigen::MatrixXd(expected));
  // n = 2 is controllers.h's [[a1, a2], [a2, a3]].
  PchGains<double> two;
  two.a << 0.05, 0.0001, 0.0002;
  g.a = two.a;
  EXPECT_EQ(Eigen::MatrixXd(g.Md()), Eigen::MatrixXd(two.Md()));
  g.a.resize(5);
  EXPECT_THROW(g.Md(), std::invalid_argument);
}

TEST(ChainLaws, MdPositiveDefiniteMatchesEigenvalues) {
  Sampler s(7);
  int positive = 0, negative = 0;
  for (int i = 0; i < 20000; ++i) {
    const int n = 1 + i % kMaxFixedDof;
    // A symmetric matrix whose eigenvalues straddle zero about a fifth of the time.
    Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, n);
    B = B * B.transpose();
    B.diagonal().array() -= s.Uniform(0.0, 0.3) * B.trace() / n;
    ChainPchGains<double> g;
    g.a = UpperTriangle(B);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(B);
    const double lmin = eig.eigenvalues().minCoeff(), lmax = eig.eigenvalues().cwiseAbs().maxCoeff();
    if (std::abs(lmin) < 1e-12 * lmax) continue;  // within rounding of singular
    const bool by_eigen = lmin > 0.0;
    EXPECT_EQ(IsMdPositiveDefinite(g), by_eigen) << "n = " << n << ", a = " << g.a.transpose();
    (by_eigen ? positive : negative)++;
  }
  EXPECT_GT(positive, 2000);
  EXPECT_GT(negative, 2000);
  // All 2×2 principal minors positive, yet indefinite.
  Eigen::Matrix3d m;
  m << 1, 0.9, -0.9, 0.9, 1, 0.9, -0.9, 0.9, 1;
  ChainPchGains<double> g;
  g.a = UpperTriangle(m);
  EXPECT_FALSE(IsMdPositiveDefinite(g));
}

TEST(ChainLaws, IsValidNamesTheFirstBrokenRule) {
  Sampler s(8);
  const ChainControllerParams<double> good = RandomChainGains(s, 3, ControllerType::kHybrid);
  std::string error, field;
  ASSERT_TRUE(good.IsValid(&error, &field)) << error;
  const auto broken = [&](ChainControllerParams<double> c) {
    error.clear();
    field.clear();
    EXPECT_FALSE(c.IsValid(&error, &field));
    return field;
  };
  ChainControllerParams<double> c = good;
  c.backstepping.k2.resize(2);
  EXPECT_EQ(broken(c), "backstepping/k2");
  EXPECT_NE(error.find("2 entries for 3 joints"), std::string::npos) << error;
  c = good;
  c.backstepping.k1(1) = -1.0;
  EXPECT_EQ(broken(c), "backstepping/k1/1");
  c = good;
  c.pch.KP(2) = 0.0;
  EXPECT_EQ(broken(c), "pch/KP/2");
  c = good;
  c.pch.KD(0) = 0.0;  // non-negative is allowed, as in the 2-joint reader
  EXPECT_TRUE(c.IsValid(&error, &field)) << error;
  c.pch.KD(0) = std::nan("");
  EXPECT_EQ(broken(c), "pch/KD/0");
  c = good;
  c.pch.a.resize(5);
  EXPECT_EQ(broken(c), "pch/a");
  EXPECT_NE(error.find("n(n+1)/2 = 6"), std::string::npos) << error;
  c = good;
  Eigen::Matrix3d m;
  m << 1, 0.9, -0.9, 0.9, 1, 0.9, -0.9, 0.9, 1;
  c.pch.a = UpperTriangle(m);
  EXPECT_EQ(broken(c), "pch/a");
  EXPECT_NE(error.find("not positive definite"), std::string::npos) << error;
  c = good;
  c.T_C = 0.0;
  EXPECT_EQ(broken(c), "T_C");
  c = good;
  c.beta = -0.1;
  EXPECT_EQ(broken(c), "beta");
  c = good;
  c.backstepping.k1.resize(0);
  c.backstepping.k2.resize(0);
  EXPECT_EQ(broken(c), "backstepping/k1");
  // A backstepping controller needs no PCH gains, a PCH controller no backstepping ones.
  c = good;
  c.type = ControllerType::kBackstepping;
  c.pch = ChainPchGains<double>();
  EXPECT_TRUE(c.IsValid(&error, &field)) << error;
  c = good;
  c.type = ControllerType::kPch;
  c.backstepping = ChainBacksteppingGains<double>();
  EXPECT_TRUE(c.IsValid(&error, &field)) << error;
  EXPECT_EQ(c.dof(), 3);
  // The paper's gains are valid for n = 2.
  EXPECT_TRUE(ToChainParams(ControllerParams<double>()).IsValid(&error, &field)) << error;
}

// The message as every IsValid of the library's gives it (options_check.h):
// "<field>: <rule>", a rule about the field's value ending ", got <value>";
// Jet gains give their values' message.
TEST(ChainLaws, IsValidMessageIsTheLibrarys) {
  Sampler s(9);
  const ChainControllerParams<double> good = RandomChainGains(s, 3, ControllerType::kHybrid);
  const auto message = [](const auto& c, const std::string& expected_field) {
    std::string error, field;
    EXPECT_FALSE(c.IsValid(&error, &field));
    EXPECT_EQ(field, expected_field);
    return error;
  };
  using J = ceres::Jet<double, 3>;
  ChainControllerParams<double> c = good;
  c.backstepping.k1(1) = -1.0;
  EXPECT_EQ(message(c, "backstepping/k1/1"), "backstepping/k1/1: backstepping/k1 must be positive and finite, got -1.0");
  EXPECT_EQ(message(CastGains<J>(c), "backstepping/k1/1"), message(c, "backstepping/k1/1"));
  c = good;
  c.pch.KD(2) = -0.5;
  EXPECT_EQ(message(c, "pch/KD/2"), "pch/KD/2: pch/KD must be non-negative and finite, got -0.5");
  c = good;
  c.pch.a(4) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(c, "pch/a/4").rfind("pch/a/4: pch/a must be finite, got ", 0), 0u) << message(c, "pch/a/4");
  c = good;
  c.pch.a << 1, 2, 0, 1, 0, 1;  // Md12 = 2 > 1: indefinite
  EXPECT_EQ(message(c, "pch/a"), "pch/a = [1.0, 2.0, 0.0, 1.0, 0.0, 1.0] (Md's upper triangle, row by row) is not positive definite");
  c = good;
  c.T_C = 0.0;
  EXPECT_EQ(message(c, "T_C"), "T_C must be positive and finite, got 0.0");
  EXPECT_EQ(message(CastGains<J>(c), "T_C"), "T_C must be positive and finite, got 0.0");
  c = good;
  c.t1 = -0.25;
  EXPECT_EQ(message(c, "t1"), "t1 must be non-negative and finite, got -0.25");
  c = good;
  c.beta = 0.0;
  EXPECT_EQ(message(c, "beta"), "beta must be positive and finite, got 0.0");
  c = good;
  c.backstepping.k2.resize(2);
  EXPECT_EQ(message(c, "backstepping/k2"), "backstepping/k2 has 2 entries for 3 joints");
}

TEST(ChainLaws, WrongLengthsThrow) {
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  Sampler s(9);
  const ChainControllerParams<double> c = RandomChainGains(s, 2, ControllerType::kHybrid);  // 2 gains, 3 joints
  const ChainControllerInput<double> in = RandomInput(s, 3);
  EXPECT_THROW(ChainBacksteppingTorque(chain, kGravity, c.backstepping, in), std::invalid_argument);
  EXPECT_THROW(ChainPchTorque(chain, kGravity, c.pch, in), std::invalid_argument);
  const ChainControllerParams<double> c3 = RandomChainGains(s, 3, ControllerType::kHybrid);
  ChainControllerInput<double> short_ref = in;
  short_ref.ref.ddqd.resize(2);
  EXPECT_THROW(ChainControllerTorque(chain, kGravity, c3, 1.0, c3.t1, short_ref), std::invalid_argument);
  // Terms evaluated for backstepping lack what PCH needs.
  const ChainModelTerms<double> bs_terms =
      EvaluateChainModel(chain, in.q, in.dq, kGravity, ControllerType::kBackstepping);
  EXPECT_THROW(ChainPchTorque(bs_terms, c3.pch, in), std::invalid_argument);
  EXPECT_NO_THROW(ChainControllerTorque(chain, kGravity, c3, 1.0, c3.t1, in));
}

// ---- (a) two forms of one law: the paper's SCARA ----

// Each law on paper_scara.urdf (gravity set, but it does no work on vertical
// axes) against controllers.h with the consistent model. Round-off relative
// to the largest term of each row: M from the URDF agrees with the closed form
// to a few ulps (rigid_body_dynamics_test), amplified by cond(M) ≤ 8 and
// cond(Md) ≤ ~20 (RandomMd); measured 1.2e-15, and 1e-12 leaves headroom while
// any wrong sign, side or index is an O(1) relative error.
TEST(ChainLaws, EqualTheTwoJointLawsOnThePaperScara) {
  const Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  ASSERT_EQ(chain.dof(), 2);
  Sampler s(2024);
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    // i = 0: the paper's gains; then random ones, of every type.
    const ControllerType type = i % 3 == 0 ? ControllerType::kHybrid
                                           : (i % 3 == 1 ? ControllerType::kBackstepping : ControllerType::kPch);
    ControllerParams<double> two;
    if (i > 0) {
      const ChainControllerParams<double> r = RandomChainGains(s, 2, type);
      two.type = type;
      two.backstepping.k1 = r.backstepping.k1;
      two.backstepping.k2 = r.backstepping.k2;
      two.pch.KP = r.pch.KP;
      two.pch.KD = r.pch.KD;
      two.pch.a = r.pch.a;
      two.T_C = r.T_C;
      two.t1 = r.t1;
    }
    const ChainControllerParams<double> c = ToChainParams(two);
    const ChainControllerInput<double> in = RandomInput(s, 2);
    const ControllerInput<double> in2 = TwoJoint(in);
    const double t = i % 7 == 0 ? 0.5 * two.t1 : s.Uniform(0.0, 1.0);  // sometimes before t1

    const ModelTerms<double> m2 = EvaluateModel<double>(ModelType::kConsistent, in2.q, in2.dq);
    const Eigen::Vector2d bs2 = BacksteppingTorque(ModelType::kConsistent, two.backstepping, in2);
    const Eigen::Vector2d pch2 = PchTorque(ModelType::kConsistent, two.pch, in2);
    const Eigen::Vector2d hyb2 = ControllerTorque(ModelType::kConsistent, two, t, two.t1, in2);
    const Eigen::Vector2d bs = ChainBacksteppingTorque(chain, kGravity, c.backstepping, in);
    const Eigen::Vector2d pch = ChainPchTorque(chain, kGravity, c.pch, in);
    const Eigen::Vector2d hyb = ChainControllerTorque(chain, kGravity, c, t, c.t1, in);

    // Row scales: the sizes of the terms each law adds up.
    const Eigen::Vector2d e1 = (in2.q - in2.ref.qd).cwiseAbs(), de = (in2.dq - in2.ref.dqd).cwiseAbs();
    const Eigen::Vector2d k1 = two.backstepping.k1, k2 = two.backstepping.k2;
    const Eigen::Vector2d v_scale =
        k2.cwiseProduct(in2.dq.cwiseAbs() + k1.cwiseProduct(e1) + in2.ref.dqd.cwiseAbs()) + k1.cwiseProduct(de) +
        in2.ref.ddqd.cwiseAbs();
    const Eigen::Vector2d bs_scale = m2.M.cwiseAbs() * v_scale + (m2.C.cwiseAbs() * in2.dq.cwiseAbs());
    const Eigen::Matrix2d Md = two.pch.Md();
    const Eigen::Vector2d pch_scale =
        (Md.cwiseAbs() * m2.Minv.cwiseAbs()) * two.pch.KP.cwiseProduct(e1) +
        two.pch.KD.cwiseProduct((Md.inverse().cwiseAbs() * m2.M.cwiseAbs()) * de) + m2.dHdq.cwiseAbs();
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(bs(j), bs2(j), 1e-12 * bs_scale(j)) << "sample " << i << " joint " << j;
      EXPECT_NEAR(pch(j), pch2(j), 1e-12 * pch_scale(j)) << "sample " << i << " joint " << j;
      EXPECT_NEAR(hyb(j), hyb2(j), 1e-12 * (bs_scale(j) + pch_scale(j))) << "sample " << i << " joint " << j;
      worst = std::max({worst, std::abs(bs(j) - bs2(j)) / bs_scale(j), std::abs(pch(j) - pch2(j)) / pch_scale(j)});
    }
  }
  RecordProperty("worst_relative_difference", Shown(worst));
}

// ---- (b) gravity compensation: the planar arm held still ----

// g(q) = ∂V/∂q of planar3.urdf's potential energy V = 9.81 Σ m_i z_i (the
// joints turn about −y, so link i's angle above +x is θ_i = q1 + … + q_i and
// its centre of mass rises by its lever's sin θ): masses 2.0, 1.5, 0.8 kg,
// links 0.40, 0.35 m, centres of mass at 0.2, 0.175, 0.125 m.
Eigen::Vector3d Planar3Gravity(const Eigen::Vector3d& q) {
  const double g = 9.81, m1 = 2.0, m2 = 1.5, m3 = 0.8, l1 = 0.40, l2 = 0.35, c1 = 0.2, c2 = 0.175, c3 = 0.125;
  const double C1 = std::cos(q(0)), C2 = std::cos(q(0) + q(1)), C3 = std::cos(q(0) + q(1) + q(2));
  Eigen::Vector3d tau;
  tau(2) = g * m3 * c3 * C3;
  tau(1) = g * (m2 * c2 * C2 + m3 * (l2 * C2 + c3 * C3));
  tau(0) = g * (m1 * c1 * C1 + m2 * (l1 * C1 + c2 * C2) + m3 * (l1 * C1 + l2 * C2 + c3 * C3));
  return tau;
}

TEST(ChainLaws, AtRestOnTheTargetEachLawHoldsThePlanarArmAgainstGravity) {
  const Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  ASSERT_EQ(chain.dof(), 3);
  Sampler s(3);
  for (int i = 0; i < 200; ++i) {
    const ControllerType type = i % 3 == 0 ? ControllerType::kHybrid
                                           : (i % 3 == 1 ? ControllerType::kBackstepping : ControllerType::kPch);
    const ChainControllerParams<double> c = RandomChainGains(s, 3, type);
    ChainControllerInput<double> in;
    in.q = s.Vector(3, -2.8, 2.8);
    in.dq = JointVector<double>::Zero(3);
    in.ref.qd = in.q;
    in.ref.dqd = JointVector<double>::Zero(3);
    in.ref.ddqd = JointVector<double>::Zero(3);
    const Eigen::Vector3d expected = Planar3Gravity(in.q);
    ASSERT_GT(expected.cwiseAbs().maxCoeff(), 0.5);  // gravity acts (|g| up to ~15 N·m)
    const Eigen::Vector3d tau = ChainControllerTorque(chain, kGravity, c, s.Uniform(0, 1), c.t1, in);
    // Round-off of terms of size ~15 N·m; zero error means no gain enters.
    EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-12 * 15) << ToString(type) << " sample " << i;
    // The plant (the same arm) then does not accelerate: M q̈ = τ − C q̇ − g = 0.
    const JointVector<double> hold = InverseDynamics(chain, in.q, in.dq, in.ref.ddqd, kGravity);  // q̈ = 0
    EXPECT_LT((tau - Eigen::Vector3d(hold)).cwiseAbs().maxCoeff(), 1e-12 * 15);
  }
}

// ---- (c) backstepping's closed loop on the six-axis arm ----

// e1(t) of ė1 = −k1 e1 + e2, ė2 = −k2 e2 from e1(0), ė1(0) (k1 ≠ k2).
double BacksteppingError(double k1, double k2, double e0, double de0, double t) {
  const double e2_0 = de0 + k1 * e0;
  return e0 * std::exp(-k1 * t) + e2_0 * (std::exp(-k2 * t) - std::exp(-k1 * t)) / (k1 - k2);
}

TEST(ChainLaws, BacksteppingClosedLoopFollowsItsLinearErrorDynamics) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  const int n = chain.dof();
  ASSERT_EQ(n, 6);
  ChainBacksteppingGains<double> g;
  g.k1.resize(n);
  g.k2.resize(n);
  g.k1 << 2, 3, 4, 5, 6, 8;
  g.k2 << 20, 15, 25, 12, 30, 18;
  // A cosine per joint (paper Sec. V.B's shape), started off the reference.
  JointVector<double> offset(n), amplitude(n), omega(n), e0(n), de0(n);
  offset << 0.1, -0.8, 1.2, -0.5, 0.7, 0.2;
  amplitude << 0.5, 0.3, 0.4, 0.6, 0.5, 0.8;
  omega << M_PI, 2.0, 1.5, 2.5, 3.0, 1.0;
  e0 << 0.2, -0.15, 0.1, 0.25, -0.3, 0.05;
  de0 << -0.5, 0.4, 0.0, 1.0, -0.2, 0.3;
  const auto reference = [&](double t) {
    ChainReferenceSample r;
    r.qd = offset - amplitude.cwiseProduct((omega * t).array().cos().matrix());
    r.dqd = amplitude.cwiseProduct(omega).cwiseProduct((omega * t).array().sin().matrix());
    r.ddqd = amplitude.cwiseProduct(omega).cwiseProduct(omega).cwiseProduct((omega * t).array().cos().matrix());
    return r;
  };
  // The plant: q̈ = M⁻¹ (τ − C q̇ − g) with M⁻¹ by Eigen's LU (not the laws' Cholesky).
  using State = Eigen::Matrix<double, 12, 1>;
  const JointVector<double> zero = JointVector<double>::Zero(n);
  const auto rhs = [&](double t, const State& x) {
    ChainControllerInput<double> in;
    in.q = x.head(n);
    in.dq = x.tail(n);
    in.ref = reference(t);
    const JointVector<double> tau = ChainBacksteppingTorque(chain, kGravity, g, in);
    const JointVector<double> bias = InverseDynamics(chain, in.q, in.dq, zero, kGravity);
    const Eigen::MatrixXd M = MassMatrix(chain, in.q);
    State dx;
    dx.head(n) = in.dq;
    dx.tail(n) = M.partialPivLu().solve(Eigen::VectorXd(tau - bias));
    return dx;
  };
  const ChainReferenceSample r0 = reference(0.0);
  State x;
  x.head(n) = r0.qd + e0;
  x.tail(n) = r0.dqd + de0;
  // RK4, h = 1 ms, to 2 s: k2 h ≤ 0.03, so the local error of the linear error
  // system is ~(k2 h)⁵/120 ≈ 2e-10 of its size; the run's worst error is
  // measured 2e-10 rad, and 1e-8 rad leaves headroom while a wrong term of the
  // law (a sign, the gravity, a gain on the wrong side) is 1e-3 rad or more.
  const double h = 1e-3;
  double worst = 0.0;
  for (int step = 1; step <= 2000; ++step) {
    const double t = (step - 1) * h;
    const State a = rhs(t, x);
    const State b = rhs(t + h / 2, x + h / 2 * a);
    const State c = rhs(t + h / 2, x + h / 2 * b);
    const State d = rhs(t + h, x + h * c);
    x += h / 6 * (a + 2 * b + 2 * c + d);
    const ChainReferenceSample r = reference(t + h);
    for (int j = 0; j < n; ++j) {
      const double expected = BacksteppingError(g.k1(j), g.k2(j), e0(j), de0(j), t + h);
      worst = std::max(worst, std::abs(x(j) - r.qd(j) - expected));
    }
  }
  EXPECT_LT(worst, 1e-8);
  RecordProperty("worst_error_rad", Shown(worst));
  // And the error has died out (e^{−k1 t} at t = 2 s is at most e^{−4} ≈ 0.018).
  const ChainReferenceSample r = reference(2.0);
  for (int j = 0; j < n; ++j) EXPECT_LT(std::abs(x(j) - r.qd(j)), 0.02 * std::abs(e0(j)) + 0.02 * std::abs(de0(j)));
}

// ---- (d) Jet derivatives against central differences ----

// The hybrid's 46 gains of the six-axis arm: k1, k2, KP, KD (6 each), a (21), T_C.
constexpr int kGains = 46;
using GainJet = ceres::Jet<double, kGains>;

Eigen::VectorXd Pack(const ChainControllerParams<double>& c) {
  Eigen::VectorXd x(kGains);
  x << Eigen::VectorXd(c.backstepping.k1), Eigen::VectorXd(c.backstepping.k2), Eigen::VectorXd(c.pch.KP),
      Eigen::VectorXd(c.pch.KD), Eigen::VectorXd(c.pch.a), c.T_C;
  return x;
}

template <typename T>
ChainControllerParams<T> Unpack(const ChainControllerParams<double>& like,
                                const Eigen::Matrix<T, Eigen::Dynamic, 1>& x) {
  ChainControllerParams<T> c = CastGains<T>(like);
  c.backstepping.k1 = x.segment(0, 6);
  c.backstepping.k2 = x.segment(6, 6);
  c.pch.KP = x.segment(12, 6);
  c.pch.KD = x.segment(18, 6);
  c.pch.a = x.segment(24, 21);
  c.T_C = x(45);
  return c;
}

TEST(ChainLaws, JetDerivativesWithRespectToTheGainsMatchCentralDifferences) {
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  Sampler s(44);
  for (int sample = 0; sample < 4; ++sample) {
    ChainControllerParams<double> c = RandomChainGains(s, 6, ControllerType::kHybrid);
    c.t1 = 0.01;
    const double t = 0.2;  // c_BS = exp(−0.19/T_C): both laws weigh in
    const ChainControllerInput<double> in = RandomInput(s, 6);
    const Eigen::VectorXd x = Pack(c);
    Eigen::Matrix<GainJet, Eigen::Dynamic, 1> xj(kGains);
    for (int k = 0; k < kGains; ++k) xj(k) = GainJet(x(k), k);
    // Double state, Jet gains (the mixed scalars of the laws).
    const ChainModelTerms<double> terms = EvaluateChainModel(chain, in.q, in.dq, kGravity);
    for (ControllerType type : {ControllerType::kBackstepping, ControllerType::kPch, ControllerType::kHybrid}) {
      SCOPED_TRACE(ToString(type));
      const auto law = [&](const auto& gains) {
        using G = typename std::decay_t<decltype(gains)>::Scalar;
        auto p = Unpack<G>(c, gains);
        p.type = type;
        return ChainControllerTorque(terms, p, t, p.t1, in);
      };
      const JointVector<GainJet> tau_j = law(xj);
      const Eigen::VectorXd tau = law(x);
      // The Jet's value is the double run's but for round-off (a Jet divides by multiplying
      // with the inverse).
      for (int j = 0; j < 6; ++j) EXPECT_NEAR(tau_j(j).a, tau(j), 1e-13 * tau.cwiseAbs().maxCoeff());
      for (int k = 0; k < kGains; ++k) {
        // Central differences with a relative step: the laws are linear in every
        // gain but Md (through Md⁻¹) and T_C, where the O(h²) error is ~1e-12;
        // round-off ~ε |τ| / h.
        const double hk = 1e-6 * std::abs(x(k));
        Eigen::VectorXd up = x, down = x;
        up(k) += hk;
        down(k) -= hk;
        const Eigen::VectorXd fd = (law(up) - law(down)) / (2 * hk);
        const double round_off = 1e-15 * tau.cwiseAbs().maxCoeff() / hk;
        for (int j = 0; j < 6; ++j) {
          EXPECT_NEAR(tau_j(j).v(k), fd(j), 1e-7 * fd.cwiseAbs().maxCoeff() + 10 * round_off)
              << "gain " << k << " joint " << j;
        }
      }
    }
  }
}

// Jet state (q, q̇), as a simulator's sensitivities use it, against differences.
TEST(ChainLaws, JetDerivativesWithRespectToTheStateMatchCentralDifferences) {
  using Jet = ceres::Jet<double, 12>;
  const Chain chain = ReadUrdfChain(RobotPath("ur5_like.urdf"));
  Sampler s(45);
  for (int sample = 0; sample < 4; ++sample) {
    ChainControllerParams<double> c = RandomChainGains(s, 6, ControllerType::kHybrid);
    const ChainControllerInput<double> in = RandomInput(s, 6);
    const ChainControllerParams<Jet> cj = CastGains<Jet>(c);
    ChainControllerInput<Jet> inj;
    inj.q.resize(6);
    inj.dq.resize(6);
    for (int i = 0; i < 6; ++i) {
      inj.q(i) = Jet(in.q(i), i);
      inj.dq(i) = Jet(in.dq(i), 6 + i);
    }
    inj.ref = in.ref;
    const double t = 0.3;
    const JointVector<Jet> tau_j = ChainControllerTorque(chain, kGravity, cj, t, c.t1, inj);
    const auto at = [&](int k, double step) {
      ChainControllerInput<double> y = in;
      (k < 6 ? y.q(k) : y.dq(k - 6)) += step;
      return Eigen::VectorXd(ChainControllerTorque(chain, kGravity, c, t, c.t1, y));
    };
    for (int k = 0; k < 12; ++k) {
      // Fourth-order differences, step 1e-3: error O(h⁴) plus round-off ~ε/h.
      const double h = 1e-3;
      const Eigen::VectorXd fd = (-at(k, 2 * h) + 8 * at(k, h) - 8 * at(k, -h) + at(k, -2 * h)) / (12 * h);
      const double round_off = 1e-15 * at(k, 0).cwiseAbs().maxCoeff() / h;
      for (int j = 0; j < 6; ++j) {
        EXPECT_NEAR(tau_j(j).v(k), fd(j), 1e-7 * fd.cwiseAbs().maxCoeff() + 10 * round_off)
            << "state " << k << " joint " << j;
      }
    }
  }
}

}  // namespace chain_laws_test
}  // namespace scaratune
