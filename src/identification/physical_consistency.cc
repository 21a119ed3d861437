#include "scaratune/identification/physical_consistency.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace scaratune {

namespace physical_consistency_internal {

using Vector10 = Eigen::Matrix<double, 10, 1>;

// A symmetric 4 × 4 as 10 numbers, off-diagonals times √2, so that |svec S| = |S|_F
// and the Frobenius projection onto a cone of matrices is the Euclidean one of svec.
Vector10 Svec(const Eigen::Matrix4d& S) {
  const double r2 = std::sqrt(2.0);
  Vector10 v;
  v << S(0, 0), S(1, 1), S(2, 2), S(3, 3), r2 * S(0, 1), r2 * S(0, 2), r2 * S(0, 3), r2 * S(1, 2), r2 * S(1, 3),
      r2 * S(2, 3);
  return v;
}

Eigen::Matrix4d Unsvec(const Vector10& v) {
  const double s = 1.0 / std::sqrt(2.0);
  Eigen::Matrix4d S;
  S << v(0), s * v(4), s * v(5), s * v(6), s * v(4), v(1), s * v(7), s * v(8), s * v(5), s * v(7), v(2), s * v(9),
      s * v(6), s * v(8), s * v(9), v(3);
  return S;
}

// ℓ: the chain's longest joint offset (0.1 m if all are zero).
double ChainLength(const Chain& chain) {
  double l = 0.0;
  for (const ChainJoint& joint : chain.joints) l = std::max(l, joint.origin_translation.norm());
  return l > 0.0 ? l : 0.1;
}

// The QP of the header in the free (requested) parameters x, π = fixed + P x:
// minimise ½ |A x − b|², subject to v = G x + g0 in the cones (10 rows per moving
// body: svec(D J D) ⪰ ε; then one row per free friction coefficient: ≥ 0).
struct Problem {
  std::vector<int> free;  // standard index of each x
  Eigen::VectorXd fixed;  // π, zero at the free indices
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  Eigen::MatrixXd G;
  Eigen::VectorXd g0;
  int bodies = 0;  // 10-row blocks first
  int frictions = 0;
  std::vector<Eigen::Vector4d> scaling;  // D per body (zero for a body that does not move)
};

Problem Formulate(const Chain& prior_chain, const RegressorOptions& regressor, const BaseParameters& base,
                  const LeastSquaresResult& fit, const PhysicalConsistencyOptions& options, const Eigen::MatrixXd& Lt) {
  const int n = prior_chain.dof();
  const int r = base.rank();
  Problem P;
  P.free = base.unknowns;
  const int f = static_cast<int>(P.free.size());
  const Eigen::VectorXd prior = ChainParameters(prior_chain, regressor);
  P.fixed = prior;
  std::vector<int> column_of(prior.size(), -1);  // x index of a standard parameter
  for (int c = 0; c < f; ++c) {
    P.fixed(P.free[c]) = 0.0;
    column_of[P.free[c]] = c;
  }
  // Step 1: the data rows Lᵀ (K π − β̂), then a prior row per free parameter.
  const double length = ChainLength(prior_chain);
  P.A = Eigen::MatrixXd::Zero(r + f, f);
  P.b.resize(r + f);
  for (int c = 0; c < f; ++c) P.A.block(0, c, r, 1) = Lt * base.K.col(P.free[c]);
  P.b.head(r) = Lt * (fit.estimate - base.K * P.fixed);
  const auto prior_mass = [&](int body) {
    const double m = prior_chain.bodies[static_cast<std::size_t>(body)].mass;
    return m > 0.0 && std::isfinite(m) ? m : 1.0;
  };
  for (int c = 0; c < f; ++c) {
    const int k = P.free[c];
    double scale = 1.0;  // friction
    if (k < 10 * n) {
      const int within = k % 10;
      scale = prior_mass(k / 10) * (within == 0 ? 1.0 : (within < 4 ? length : length * length));
    }
    const double gain = options.prior_weight / scale;
    P.A(r + c, c) = gain;
    P.b(r + c) = gain * prior(k);
  }
  // Step 2: the cone rows, svec(D J(π) D) per body with a free parameter, J linear in π.
  std::vector<int> moving;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 10; ++k) {
      if (column_of[10 * i + k] >= 0) {
        moving.push_back(i);
        break;
      }
    }
  }
  std::vector<int> friction;
  for (int k = 10 * n; k < prior.size(); ++k) {
    if (column_of[k] >= 0) friction.push_back(k);
  }
  P.bodies = static_cast<int>(moving.size());
  P.frictions = static_cast<int>(friction.size());
  P.scaling.assign(static_cast<std::size_t>(n), Eigen::Vector4d::Zero());
  P.G = Eigen::MatrixXd::Zero(10 * P.bodies + P.frictions, f);
  P.g0 = Eigen::VectorXd::Zero(P.G.rows());
  for (int b = 0; b < P.bodies; ++b) {
    const int i = moving[b];
    const double s = 1.0 / std::sqrt(prior_mass(i));
    const Eigen::Vector4d D(s / length, s / length, s / length, s);
    P.scaling[static_cast<std::size_t>(i)] = D;
    const auto normalized = [&](const Vector10& body) {
      return Svec(D.asDiagonal() * PseudoInertia(body) * D.asDiagonal());
    };
    for (int k = 0; k < 10; ++k) {
      const Vector10 unit = Vector10::Unit(k);
      if (column_of[10 * i + k] >= 0) P.G.block(10 * b, column_of[10 * i + k], 10, 1) = normalized(unit);
    }
    P.g0.segment<10>(10 * b) = normalized(P.fixed.segment<10>(10 * i));
  }
  for (int t = 0; t < P.frictions; ++t) P.G(10 * P.bodies + t, column_of[friction[t]]) = 1.0;
  return P;
}

// The inequality constraints at x: F_b = D J_b D − ε 1 (4 × 4) per moving body, and
// the friction coefficients; strictly feasible when every F_b ≻ 0 and every coefficient > 0.
struct Slacks {
  std::vector<Eigen::Matrix4d> F;
  Eigen::VectorXd friction;
};

Slacks SlacksAt(const Problem& P, const Eigen::VectorXd& x, double epsilon) {
  const Eigen::VectorXd v = P.G * x + P.g0;
  Slacks s;
  for (int b = 0; b < P.bodies; ++b) {
    s.F.push_back(Unsvec(v.segment<10>(10 * b)) - epsilon * Eigen::Matrix4d::Identity());
  }
  s.friction = v.tail(P.frictions);
  return s;
}

// −Σ log det F_b − Σ log f_t, or +∞ outside the feasible set.
double BarrierOf(const Slacks& s) {
  double phi = 0.0;
  for (const Eigen::Matrix4d& F : s.F) {
    const Eigen::LLT<Eigen::Matrix4d> llt(F);
    if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    const Eigen::Vector4d d = llt.matrixLLT().diagonal();
    if (!(d.minCoeff() > 0.0)) return std::numeric_limits<double>::infinity();
    phi -= 2.0 * d.array().log().sum();
  }
  for (Eigen::Index t = 0; t < s.friction.size(); ++t) {
    if (!(s.friction(t) > 0.0)) return std::numeric_limits<double>::infinity();
    phi -= std::log(s.friction(t));
  }
  return phi;
}

double Objective(const Problem& P, const Eigen::VectorXd& x) { return 0.5 * (P.A * x - P.b).squaredNorm(); }

// The Newton step of t f0 + φ at x as a least-squares problem (header):
// rows √t A against √t (A x − b), and per body the barrier's square root
// B_kl = svec(F^-½ F_k F^-½) against −svec(1), per friction 1/f against −1.
Eigen::VectorXd NewtonStep(const Problem& P, const Eigen::VectorXd& x, const Slacks& s, double t, double* decrement) {
  const Eigen::Index f = x.size();
  const Eigen::Index rows = P.A.rows() + 10 * P.bodies + P.frictions;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(rows, f);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(rows);
  const double st = std::sqrt(t);
  M.topRows(P.A.rows()) = st * P.A;
  e.head(P.A.rows()) = st * (P.A * x - P.b);
  Eigen::Index row = P.A.rows();
  for (int b = 0; b < P.bodies; ++b, row += 10) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(s.F[static_cast<std::size_t>(b)]);
    const Eigen::Matrix4d root_inverse = eigen.operatorInverseSqrt();
    for (Eigen::Index k = 0; k < f; ++k) {
      const Vector10 column = P.G.block<10, 1>(10 * b, k);
      if (column.cwiseAbs().maxCoeff() == 0.0) continue;
      M.block<10, 1>(row, k) = Svec(root_inverse * Unsvec(column) * root_inverse);
    }
    e.segment<10>(row) = -Svec(Eigen::Matrix4d::Identity());
  }
  for (int t_row = 0; t_row < P.frictions; ++t_row, ++row) {
    M.row(row) = P.G.row(10 * P.bodies + t_row) / s.friction(t_row);
    e(row) = -1.0;
  }
  const Eigen::VectorXd step = -M.colPivHouseholderQr().solve(e);
  *decrement = -(M.transpose() * e).dot(step);  // λ² = −∇ᵀ Δ
  return step;
}

// The barrier method from a strictly feasible x (header).
Eigen::VectorXd SolveBarrier(const Problem& P, Eigen::VectorXd x, const PhysicalConsistencyOptions& options,
                             int* newton_steps, bool* converged) {
  *newton_steps = 0;
  *converged = false;
  const double cones = 4.0 * P.bodies + P.frictions;
  if (cones == 0.0) {  // nothing constrained: the least-squares minimum
    *converged = true;
    return P.A.colPivHouseholderQr().solve(P.b);
  }
  double t = 1.0;  // a misfit of one standard error weighs as much as the barrier
  for (;;) {
    // Centering: Newton with a backtracking line search that stays feasible.
    for (;;) {
      const Slacks s = SlacksAt(P, x, options.margin);
      double decrement = 0.0;
      const Eigen::VectorXd step = NewtonStep(P, x, s, t, &decrement);
      // λ²/2 bounds t f0 + φ above its minimum (Boyd & Vandenberghe §9.5.1): 1e-9 is round-off for t f0.
      if (!(0.5 * decrement > 1e-9) || *newton_steps >= options.max_newton_steps) break;
      ++*newton_steps;
      const double value = t * Objective(P, x) + BarrierOf(s);
      double length = 1.0;
      bool decreased = false;
      for (int halving = 0; halving < 30 && !decreased; ++halving) {
        const Eigen::VectorXd trial = x + length * step;
        const double trial_value = t * Objective(P, trial) + BarrierOf(SlacksAt(P, trial, options.margin));
        decreased = trial_value < value && trial_value <= value - 0.25 * length * decrement;
        if (!decreased) length *= 0.5;
      }
      // No decrease along a Newton direction: the direction is round-off, x is centred.
      if (!decreased) break;
      x += length * step;
    }
    if (*newton_steps >= options.max_newton_steps) return x;
    if (cones / t < options.tolerance) break;
    t *= 10.0;
  }
  *converged = true;
  return x;
}

// A strictly feasible start: the prior's free parameters, a wholly free body
// moved to the nearest consistent one (D J D's eigenvalues at least 2 ε).
Eigen::VectorXd StartingPoint(const Problem& P, const Chain& prior_chain, const RegressorOptions& regressor,
                              const std::vector<Eigen::Vector4d>& scaling, double epsilon) {
  const Eigen::VectorXd prior = ChainParameters(prior_chain, regressor);
  Eigen::VectorXd pi = prior;
  const int n = prior_chain.dof();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector4d& D = scaling[static_cast<std::size_t>(i)];
    if (D(3) == 0.0) continue;  // not a moving body
    bool all_free = true;
    for (int k = 0; k < 10; ++k) {
      all_free = all_free && std::find(P.free.begin(), P.free.end(), 10 * i + k) != P.free.end();
    }
    const Eigen::Matrix4d S = D.asDiagonal() * PseudoInertia(prior.segment<10>(10 * i)) * D.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(S);
    if (eigen.eigenvalues()(0) > 2.0 * epsilon) continue;
    if (!all_free) {
      throw std::invalid_argument("ProjectToPhysical: link '" + prior_chain.bodies[static_cast<std::size_t>(i)].link +
                                  "' has known parameters but is not a real body in the prior (request all ten of "
                                  "its parameters, or give a consistent prior)");
    }
    const Eigen::Matrix4d& V = eigen.eigenvectors();
    const Eigen::Matrix4d S_fixed = V * eigen.eigenvalues().cwiseMax(2.0 * epsilon).asDiagonal() * V.transpose();
    const Eigen::Matrix4d J = D.cwiseInverse().asDiagonal() * S_fixed * D.cwiseInverse().asDiagonal();
    // π from J: m = J33, h = J(0:3, 3), Ī_O = tr(Σ) 1 − Σ.
    const Eigen::Matrix3d I = J.topLeftCorner<3, 3>().trace() * Eigen::Matrix3d::Identity() - J.topLeftCorner<3, 3>();
    pi.segment<10>(10 * i) << J(3, 3), J(0, 3), J(1, 3), J(2, 3), I(0, 0), I(1, 0), I(1, 1), I(2, 0), I(2, 1), I(2, 2);
  }
  for (int k = 10 * n; k < pi.size(); ++k) pi(k) = std::max(pi(k), 1e-3);
  Eigen::VectorXd x(P.free.size());
  for (std::size_t c = 0; c < P.free.size(); ++c) x(static_cast<Eigen::Index>(c)) = pi(P.free[c]);
  return x;
}

}  // namespace physical_consistency_internal

bool PhysicalConsistencyOptions::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    *error = what;
    return false;
  };
  if (!(prior_weight > 0.0) || !std::isfinite(prior_weight)) return fail("prior_weight must be positive and finite");
  if (!(margin > 0.0) || !(margin < 1.0)) return fail("margin must lie in (0, 1)");
  if (!(tolerance > 0.0) || !(tolerance < 1e-3)) return fail("tolerance must lie in (0, 1e-3)");
  if (max_newton_steps < 1) return fail("max_newton_steps must be positive");
  return true;
}

Eigen::Matrix4d PseudoInertia(const Eigen::Matrix<double, 10, 1>& pi) {
  Eigen::Matrix3d I;
  I << pi(4), pi(5), pi(7), pi(5), pi(6), pi(8), pi(7), pi(8), pi(9);
  Eigen::Matrix4d J;
  J.topLeftCorner<3, 3>() = 0.5 * I.trace() * Eigen::Matrix3d::Identity() - I;
  J.topRightCorner<3, 1>() = pi.segment<3>(1);
  J.bottomLeftCorner<1, 3>() = pi.segment<3>(1).transpose();
  J(3, 3) = pi(0);
  return J;
}

bool IsPhysicallyConsistent(const Eigen::Matrix<double, 10, 1>& body) {
  if (!body.allFinite()) return false;
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(PseudoInertia(body), Eigen::EigenvaluesOnly).eigenvalues()(0) >
         0.0;
}

Eigen::Matrix<double, 10, 1> LogCholeskyOfInertial(const Eigen::Matrix<double, 10, 1>& body) {
  if (!IsPhysicallyConsistent(body)) {
    throw std::invalid_argument("LogCholeskyOfInertial: the body is not physically consistent");
  }
  // J / m = Ũ Ũᵀ with Ũ = [U3 c; 0 1], U3 U3ᵀ = Σ_c / m = (Σ − h hᵀ / m) / m; U3
  // upper triangular from the Cholesky factor of the reversed matrix.
  const double m = body(0);
  const Eigen::Vector3d c = body.segment<3>(1) / m;
  const Eigen::Matrix4d J = PseudoInertia(body);
  const Eigen::Matrix3d A = (J.topLeftCorner<3, 3>() - m * c * c.transpose()) / m;
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  P(0, 2) = P(1, 1) = P(2, 0) = 1.0;
  const Eigen::Matrix3d L = Eigen::LLT<Eigen::Matrix3d>(P * A * P).matrixL();
  const Eigen::Matrix3d U3 = P * L * P;
  Eigen::Matrix<double, 10, 1> theta;
  theta << 0.5 * std::log(m), std::log(U3(0, 0)), std::log(U3(1, 1)), std::log(U3(2, 2)), U3(0, 1), U3(1, 2), U3(0, 2),
      c(0), c(1), c(2);
  return theta;
}

PhysicallyConsistentParameters ProjectToPhysical(const Chain& prior, const RegressorOptions& regressor,
                                                 const BaseParameters& base, const LeastSquaresResult& fit,
                                                 const PhysicalConsistencyOptions& options) {
  namespace internal = physical_consistency_internal;
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("ProjectToPhysical: " + error);
  const int p = StandardParameterCount(prior.dof(), regressor);
  const int r = base.rank();
  if (static_cast<int>(base.K.cols()) != p || fit.estimate.size() != r || fit.information.rows() != r) {
    throw std::invalid_argument("ProjectToPhysical: the fit, the base parameters and the chain do not match");
  }
  // Step 1: the whitening, |Lᵀ e|² = eᵀ Cov⁻¹ e.
  const Eigen::MatrixXd Lt = Eigen::LLT<Eigen::MatrixXd>(fit.information).matrixU();
  // Step 2: the QP and its solution.
  const internal::Problem problem = internal::Formulate(prior, regressor, base, fit, options, Lt);
  PhysicallyConsistentParameters out;
  const Eigen::VectorXd start = internal::StartingPoint(problem, prior, regressor, problem.scaling, options.margin);
  const Eigen::VectorXd x = internal::SolveBarrier(problem, start, options, &out.newton_steps, &out.converged);
  // Step 3: π, its chain, and its distance from the estimate.
  out.standard = problem.fixed;
  for (std::size_t c = 0; c < problem.free.size(); ++c) {
    out.standard(problem.free[c]) = x(static_cast<Eigen::Index>(c));
  }
  // The barrier keeps every iterate strictly inside (D J D ≻ ε 1, friction > 0).
  out.chain = WithParameters(prior, out.standard, regressor);
  out.base = base.K * out.standard;
  out.mahalanobis = (Lt * (out.base - fit.estimate)).norm();
  return out;
}

}  // namespace scaratune
