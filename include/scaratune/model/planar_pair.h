// The closed form of a chain of two revolute joints with parallel axes (a
// SCARA's shoulder and elbow, any planar two-link arm), so that a 2-joint
// robot from its URDF simulates at the cost of the hand-coded model
// (model.h) rather than of the recursive algorithms (rigid_body_dynamics.h).
//
// With σ = +1 for parallel axes and −1 for opposite ones, and
// m(q2) = θc cos q2 + θs sin q2, the Lagrangian of such a chain gives
// (Spong, Hutchinson and Vidyasagar, Robot Modeling and Control, §7.4.2, with
// q2 → σ q2 and the link frames' offsets folded into θc, θs):
//   M(q)   = [θ0 + 2σ m(q2),  σ θ2 + m(q2);  σ θ2 + m(q2),  θ2],
//   C(q, q̇) from the Christoffel symbols of M (m' = dm/dq2):
//          = [σ m' q̇2,  σ m' q̇1 + m' q̇2;  −σ m' q̇1,  0],
//   g(q)   = (G1c cos q1 + G1s sin q1 + u(φ),  σ u(φ)),
//            u(φ) = G2c cos φ + G2s sin φ,  φ = q1 + σ q2,
//   ∂H/∂q  = (g1,  −m' (σ q̇1² + q̇1 q̇2) + g2)   (−½ q̇ᵀ ∂M/∂q_k q̇ + g_k).
// The consistent reading of the paper (model.h) is the case σ = 1,
// θ0 = 0.065, θ2 = 0.02934, θc = 0.003006, θs = −0.002535, g = 0.
//
// FindPlanarPair takes the seven coefficients from the chain's own M(q) and
// g(q) at three configurations, then checks the closed form against the
// recursive algorithms at random states; a chain of another shape has none.
#pragma once

#include <cmath>
#include <optional>

#include <Eigen/Core>

#include "scaratune/core/scalar.h"
#include "scaratune/model/chain.h"
#include "scaratune/model/model.h"

namespace scaratune {

struct PlanarPair {
  double sigma = 1.0;                    // +1: parallel axes, −1: opposite
  double theta0 = 0.0, theta2 = 0.0;     // kg·m²
  double theta_c = 0.0, theta_s = 0.0;   // kg·m²
  bool gravity = false;                  // g(q) ≠ 0: the plane is not horizontal
  double G1c = 0.0, G1s = 0.0;           // N·m
  double G2c = 0.0, G2s = 0.0;           // N·m
};

// The closed form of `chain` in the gravity field a_g (m/s², root frame), if
// it has exactly two revolute joints with parallel (or opposite) axes and the
// closed form matches MassMatrixAndBiasForces and dHdq at 16 random states to
// 1e-12 of their scale; std::nullopt otherwise.
std::optional<PlanarPair> FindPlanarPair(const Chain& chain, const Eigen::Vector3d& gravity);

// M(q), M⁻¹, C(q, q̇) and ∂H/∂q (and g(q) when pair.gravity) from s2 = sin q2
// and c2 = cos q2, as EvaluateModelAt does for the hand-coded models.
template <typename T>
ModelTerms<T> EvaluatePlanarPairAt(const PlanarPair& pair, const T& s2, const T& c2, const Vec2<T>& q,
                                   const Vec2<T>& dq) {
  using std::cos;
  using std::sin;
  const double sigma = pair.sigma;
  const T m = pair.theta_c * c2 + pair.theta_s * s2;
  const T dm = pair.theta_s * c2 - pair.theta_c * s2;  // m'
  ModelTerms<T> terms;
  terms.M(0, 0) = pair.theta0 + 2.0 * sigma * m;
  terms.M(0, 1) = sigma * pair.theta2 + m;
  terms.M(1, 0) = terms.M(0, 1);
  terms.M(1, 1) = T(pair.theta2);
  terms.Minv = Inverse2<T>(terms.M);
  terms.C(0, 0) = sigma * dm * dq(1);
  terms.C(0, 1) = sigma * dm * dq(0) + dm * dq(1);
  terms.C(1, 0) = -sigma * dm * dq(0);
  terms.C(1, 1) = T(0.0);
  terms.dHdq(0) = T(0.0);
  terms.dHdq(1) = -dm * (sigma * dq(0) * dq(0) + dq(0) * dq(1));
  if (pair.gravity) {
    const T phi = q(0) + sigma * q(1);
    const T u = pair.G2c * cos(phi) + pair.G2s * sin(phi);
    terms.has_gravity = true;
    terms.g(0) = pair.G1c * cos(q(0)) + pair.G1s * sin(q(0)) + u;
    terms.g(1) = sigma * u;
    terms.dHdq += terms.g;
  }
  return terms;
}

}  // namespace scaratune
