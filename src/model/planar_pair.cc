#include "scaratune/model/planar_pair.h"

#include <algorithm>
#include <random>

#include "scaratune/model/rigid_body_dynamics.h"

namespace scaratune {
namespace planar_pair {  // named, not anonymous: the library is compiled in unity batches

constexpr double kHalfPi = 1.57079632679489661923;
constexpr double kPi = 3.14159265358979323846;

JointVector<double> Pair(double a, double b) {
  JointVector<double> v(2);
  v << a, b;
  return v;
}

// The seven coefficients from M(q) at q2 = 0 and π/2 and g(q) at q = (0, 0)
// and (π/2, 0) (planar_pair.h's formulas solved for them).
PlanarPair FitCoefficients(const Chain& chain, const Eigen::Vector3d& gravity, double sigma) {
  PlanarPair pair;
  pair.sigma = sigma;
  const JointMatrix<double> M0 = MassMatrix(chain, Pair(0.0, 0.0));
  const JointMatrix<double> M90 = MassMatrix(chain, Pair(0.0, kHalfPi));
  pair.theta2 = M0(1, 1);
  pair.theta_c = M0(0, 1) - sigma * pair.theta2;
  pair.theta_s = M90(0, 1) - sigma * pair.theta2;
  pair.theta0 = M0(0, 0) - 2.0 * sigma * pair.theta_c;
  const JointVector<double> g0 = GravityTorques(chain, Pair(0.0, 0.0), gravity);
  const JointVector<double> g90 = GravityTorques(chain, Pair(kHalfPi, 0.0), gravity);
  pair.G2c = sigma * g0(1);
  pair.G2s = sigma * g90(1);
  pair.G1c = g0(0) - pair.G2c;
  pair.G1s = g90(0) - pair.G2s;
  pair.gravity = pair.G1c != 0.0 || pair.G1s != 0.0 || pair.G2c != 0.0 || pair.G2s != 0.0;
  return pair;
}

// max |a − b| ≤ 1e-12 · scale over the entries.
template <typename A, typename B>
bool Near(const A& a, const B& b, double scale) {
  return (a - b).cwiseAbs().maxCoeff() <= 1e-12 * scale;
}

// The closed form against the recursive algorithms at 16 random states.
bool MatchesChain(const PlanarPair& pair, const Chain& chain, const Eigen::Vector3d& gravity) {
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> angle(-kPi, kPi), rate(-5.0, 5.0);
  for (int k = 0; k < 16; ++k) {
    const Vec2<double> q(angle(rng), angle(rng)), dq(rate(rng), rate(rng));
    const ModelTerms<double> terms = EvaluatePlanarPairAt(pair, std::sin(q(1)), std::cos(q(1)), q, dq);
    JointMatrix<double> M;
    JointVector<double> bias;
    MassMatrixAndBiasForces(chain, Pair(q(0), q(1)), Pair(dq(0), dq(1)), gravity, &M, &bias);
    const JointVector<double> dH = dHdq(chain, Pair(q(0), q(1)), Pair(dq(0), dq(1)), gravity);
    Vec2<double> bias_closed = terms.C * dq;
    if (terms.has_gravity) bias_closed += terms.g;
    const double m_scale = M.cwiseAbs().maxCoeff();
    // The bias's and ∂H/∂q's scale: their velocity part's (|M| |q̇|²) or gravity's.
    const double g_scale = std::max({std::abs(pair.G1c), std::abs(pair.G1s), std::abs(pair.G2c), std::abs(pair.G2s)});
    const double b_scale = m_scale * dq.squaredNorm() + 2.0 * g_scale;
    if (!Near(terms.M, Mat2<double>(M.topLeftCorner<2, 2>()), m_scale) ||
        !Near(bias_closed, Vec2<double>(bias.head<2>()), b_scale) ||
        !Near(terms.dHdq, Vec2<double>(dH.head<2>()), b_scale)) {
      return false;
    }
  }
  return true;
}

}  // namespace planar_pair

std::optional<PlanarPair> FindPlanarPair(const Chain& chain, const Eigen::Vector3d& gravity) {
  if (chain.dof() != 2) return std::nullopt;
  for (const ChainJoint& joint : chain.joints) {
    if (joint.type != JointType::kRevolute) return std::nullopt;
  }
  // Joint 2's axis in body 1's frame (body 1's rotation about joint 1's axis leaves that axis fixed).
  const double cosine = (chain.joints[1].origin_rotation * chain.joints[1].axis).dot(chain.joints[0].axis);
  if (std::abs(std::abs(cosine) - 1.0) > 1e-12) return std::nullopt;
  const PlanarPair pair = planar_pair::FitCoefficients(chain, gravity, cosine > 0.0 ? 1.0 : -1.0);
  if (!planar_pair::MatchesChain(pair, chain, gravity)) return std::nullopt;
  return pair;
}

}  // namespace scaratune
