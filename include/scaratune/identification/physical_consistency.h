// A physically consistent set of standard parameters from a base-parameter
// estimate (least_squares.h): every body a real rigid body (mass positive,
// rotational inertia about the centre of mass positive definite with its
// principal moments meeting the triangle inequality), so the identified robot
// can be written as a URDF and simulated.
//
// Consistency as a linear matrix inequality (Wensing, Kim, Slotine,
// "Linear matrix inequalities for physically consistent inertial parameter
// identification", IEEE RA-L 3(1), 2018): a body's 10 parameters are
// consistent exactly when its 4 × 4 pseudo-inertia
//     J = [Σ h; hᵀ m],  Σ = ½ tr(Ī_O) 1 − Ī_O  (the mass's second moments),
// is positive definite. J is linear in π, so the projection
//     minimise   (K π − β̂)ᵀ Cov⁻¹ (K π − β̂)  +  w² Σ_k ((π_k − π°_k) / s_k)²
//     subject to D_i J_i(π) D_i ⪰ ε 1 for every body with a requested parameter,
//                Fv_j, Fc_j ≥ 0 for the requested friction coefficients,
//                the known (not requested) parameters at the prior's values,
// is convex: it has one minimum, which the solver finds from any start.
// π° is the prior chain's parameters (the vendor's URDF), s_k their scales
// (per body its prior mass m° (or 1 kg), m° ℓ, m° ℓ² for mass, first moments,
// inertias; ℓ the longest joint offset of the chain; 1 for friction), and
// D_i = diag(1/ℓ, 1/ℓ, 1/ℓ, 1) / sqrt(m°) makes J_i dimensionless, so that
// ε = 1e-6 keeps each body's mass spread at least 1e-3 ℓ in every direction
// (no body collapses to a line, and round-off cannot tip its inertia about the
// COM out of definiteness).
//
// What it means: the first term is the estimate's own metric (the
// Mahalanobis distance of the base parameters), so when β̂ is reachable by
// real bodies it is met (to O(w²)), and otherwise the result is the real
// robot nearest to it as the estimate's covariance measures nearness (the
// constrained maximum-likelihood parameters under the Gaussian
// approximation). The small prior term (w = 1e-3: the prior counts as an
// observation 1000 scales wide) only chooses among the π that fit equally,
// the unidentifiable directions, and there it keeps the vendor's numbers.
//
// Solver: the barrier method (Boyd & Vandenberghe, "Convex optimization",
// 2004, §11.3): minimise t · ½ |A x − b|² − Σ log det(D J D − ε 1) − Σ log F
// by Newton's method, t × 10 until the duality gap (4 per body + 1 per
// friction coefficient) / t is below `tolerance` (on the dimensionless
// objective, ½ χ²). Each Newton step is a linear least-squares problem
// [√t A; B] Δ ≈ −[√t r; c] with B the barrier Hessian's square root, solved by
// QR, so that the data's curvature (pinning K π to its standard errors) and
// the prior's (1e-6 of it) do not meet in one ill-conditioned matrix; Newton's
// steps are affine invariant, so that spread costs no iterations. The start:
// the prior, with each body whose ten parameters are all requested moved to
// the nearest consistent one (D J D's eigenvalues raised to 2 ε); a body with
// some known parameters must be consistent in the prior (std::invalid_argument
// otherwise: no start). Why not Ceres on the log-Cholesky parametrisation
// below: consistency is then automatic, but in θ the problem is a narrow
// curved valley (the data pin K π while the prior barely holds the rest),
// where a trust-region method crawls (500 iterations did not converge on the
// paper SCARA); in π it is convex.
//
// The log-Cholesky parametrisation (Rucker & Wensing, "Smooth
// parameterization of rigid-body inertia", IEEE RA-L 7(2), 2022): J = U Uᵀ with
//     U = e^α [e^d1 s12 s13 t1; 0 e^d2 s23 t2; 0 0 e^d3 t3; 0 0 0 1],
// 10 unconstrained numbers θ covering the consistent bodies once, smoothly;
// for fits that need an unconstrained parametrisation (an output-error fit by
// Ceres), not used by the projection.
#pragma once

#include <Eigen/Core>
#include <string>

#include "scaratune/identification/base_parameters.h"
#include "scaratune/identification/least_squares.h"
#include "scaratune/model/chain.h"
#include "scaratune/model/regressor.h"

namespace scaratune {

struct PhysicalConsistencyOptions {
  double prior_weight = 1e-3;  // w
  double margin = 1e-6;        // ε, on the dimensionless D J D
  double tolerance = 1e-10;    // duality gap of ½ χ² at which the barrier method stops
  int max_newton_steps = 500;  // in all

  bool IsValid(std::string* error) const;
};

struct PhysicallyConsistentParameters {
  Eigen::VectorXd standard;  // π, consistent
  Chain chain;               // the prior chain with π (WithParameters)
  Eigen::VectorXd base;      // K π
  double mahalanobis = 0.0;  // sqrt((K π − β̂)ᵀ Cov⁻¹ (K π − β̂)): ~0 when β̂ is reachable
  bool converged = false;
  int newton_steps = 0;
};

// The pseudo-inertia J of a body's 10 parameters (m, h, Ī_O in the regressor's packing).
Eigen::Matrix4d PseudoInertia(const Eigen::Matrix<double, 10, 1>& body);

// Whether the 10 parameters of a body are consistent: J ≻ 0.
bool IsPhysicallyConsistent(const Eigen::Matrix<double, 10, 1>& body);

// The 10 log-Cholesky numbers θ = (α, d1, d2, d3, s12, s23, s13, t1, t2, t3) of
// a consistent body, and back. Throws std::invalid_argument for a body that is
// not consistent.
Eigen::Matrix<double, 10, 1> LogCholeskyOfInertial(const Eigen::Matrix<double, 10, 1>& body);
template <typename T>
Eigen::Matrix<T, 10, 1> InertialOfLogCholesky(const T* theta);

// The projection above. Throws std::invalid_argument for invalid options, a
// fit, base parameters and chain that do not match, or a body with known
// parameters that is not consistent in the prior.
PhysicallyConsistentParameters ProjectToPhysical(const Chain& prior, const RegressorOptions& regressor,
                                                 const BaseParameters& base, const LeastSquaresResult& fit,
                                                 const PhysicalConsistencyOptions& options = {});

// ---------------------------------------------------------------------------

template <typename T>
Eigen::Matrix<T, 10, 1> InertialOfLogCholesky(const T* theta) {
  using std::exp;
  // Rucker & Wensing eq. (8).
  Eigen::Matrix<T, 4, 4> U = Eigen::Matrix<T, 4, 4>::Zero();
  U(0, 0) = exp(theta[1]);
  U(1, 1) = exp(theta[2]);
  U(2, 2) = exp(theta[3]);
  U(0, 1) = theta[4];
  U(1, 2) = theta[5];
  U(0, 2) = theta[6];
  U(0, 3) = theta[7];
  U(1, 3) = theta[8];
  U(2, 3) = theta[9];
  U(3, 3) = T(1.0);
  const Eigen::Matrix<T, 4, 4> J = exp(T(2.0) * theta[0]) * (U * U.transpose());
  // m = J33, h = J(0:3, 3), Ī_O = tr(Σ) 1 − Σ.
  const T trace = J(0, 0) + J(1, 1) + J(2, 2);
  Eigen::Matrix<T, 10, 1> pi;
  pi(0) = J(3, 3);
  pi(1) = J(0, 3);
  pi(2) = J(1, 3);
  pi(3) = J(2, 3);
  pi(4) = trace - J(0, 0);  // Ixx
  pi(5) = -J(1, 0);         // Ixy
  pi(6) = trace - J(1, 1);  // Iyy
  pi(7) = -J(2, 0);         // Ixz
  pi(8) = -J(2, 1);         // Iyz
  pi(9) = trace - J(2, 2);  // Izz
  return pi;
}

}  // namespace scaratune
