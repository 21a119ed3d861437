// The paper's three control laws for a serial chain of n ≤ 7 joints
// (chain.h), in their matrix form with the controller model's gravity
// compensated, on the chain the controller believes (which may differ from
// the plant's):
//  - backstepping, paper Eq. (21) for a general reference (docs/explanation/model-and-laws.md):
//      e1 = q − qd,  x2d = −K1 e1 + q̇d,  e2 = q̇ − x2d,  ẋ2d = −K1 (q̇ − q̇d) + q̈d,
//      τ_BS = M(q) (−K2 e2 + ẋ2d) + C(q, q̇) q̇ + g(q);
//  - PCH, paper Eq. (10) in its matrix form (docs/explanation/model-and-laws.md):
//      τ_PCH = −Md M(q)⁻¹ K_P e − K_D Md⁻¹ M(q) ė + ∂H/∂q,   e = q − qd,
//      (∂H/∂q)_k = −½ q̇ᵀ (∂M/∂q_k) q̇ + g_k(q)   (rigid_body_dynamics.h, dHdq);
//  - hybrid, paper Eqs. (25)–(26), as in controllers.h:
//      τ = c_PCH τ_PCH + c_BS τ_BS,  c_BS = exp(−(t − t1)/T_C),  c_PCH = 1 − c_BS.
// K1 = diag(k1), K2 = diag(k2), K_P = diag(KP), K_D = diag(KD), one gain per
// joint; Md symmetric positive definite, given by its upper triangle row by
// row (`a`, n(n+1)/2 numbers; n = 2 is the paper's [a1, a2, a3]).
//
// On the paper's SCARA (data/robots/paper_scara.urdf, where gravity does no
// work) these are the 2-joint laws of controllers.h with the consistent model,
// to round-off (tests/chain_laws_test.cc).
//
// Scalars as in controllers.h: the chain's S (double, or T), the state's T and
// the gains' G, the torque in Promoted<T, G> (double state and Jet gains: the
// torque's derivatives with respect to the gains at a fixed state). Storage is
// fixed-size (JointVector, at most kMaxFixedDof joints) and M⁻¹, Md⁻¹ are
// Cholesky solves written out here: a call allocates nothing. Gains, terms or
// a reference whose length is not the chain's throw std::invalid_argument (as
// the dynamics do); ChainControllerParams::IsValid is the check for users.
//
// There are no default gains: the paper's apply to the paper's robot only
// (ToChainParams carries a 2-joint ControllerParams over).
#pragma once

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include "scaratune/core/scalar.h"
#include "scaratune/model/chain.h"
#include "scaratune/model/controllers.h"
#include "scaratune/model/reference.h"
#include "scaratune/model/rigid_body_dynamics.h"

namespace scaratune {

// Entries of Md's upper triangle for n joints, and their most (n = kMaxFixedDof).
constexpr int MdEntryCount(int n) { return n * (n + 1) / 2; }
inline constexpr int kMaxMdEntries = MdEntryCount(kMaxFixedDof);

template <typename T>
using MdEntries = Eigen::Matrix<T, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxMdEntries, 1>;

template <typename T>
struct ChainBacksteppingGains {
  JointVector<T> k1;  // 1/s, K1 = diag(k1)
  JointVector<T> k2;  // 1/s, K2 = diag(k2)
};

template <typename T>
struct ChainPchGains {
  JointVector<T> KP;  // K_P = diag(KP)
  JointVector<T> KD;  // K_D = diag(KD)
  // Md's upper triangle row by row: Md11, Md12, …, Md1n, Md22, …, Md2n, …, Mdnn.
  MdEntries<T> a;

  // The n × n Md of `a` (n from a's length; throws std::invalid_argument if
  // that is not n(n+1)/2 for some n ≤ kMaxFixedDof).
  JointMatrix<T> Md() const;
};

// Md of the gains is symmetric positive definite: every pivot of its Cholesky
// factorisation (on values) is positive; for n = 2 that is Sylvester's
// a1 > 0, a1 a3 − a2² > 0 of controllers.h. False when `a` has no valid length.
template <typename T>
bool IsMdPositiveDefinite(const ChainPchGains<T>& pch);

template <typename T>
struct ChainControllerParams {
  ControllerType type = ControllerType::kHybrid;
  ChainBacksteppingGains<T> backstepping;  // used by kBackstepping and kHybrid
  ChainPchGains<T> pch;                    // used by kPch and kHybrid
  T T_C = T(0.3);                          // s, coordination time (hybrid)
  double t1 = 0.0001;                      // s, blend start (hybrid)
  std::optional<double> beta;              // rad, optional re-trigger threshold (hybrid)

  // Joints the gains are for: the length of k1 (of KP for kPch).
  int dof() const { return static_cast<int>(type == ControllerType::kPch ? pch.KP.size() : backstepping.k1.size()); }

  // The rules, the first broken one in *error and its field in *field
  // ("backstepping/k1/2", "pch/a", "T_C", ...), for the gains the type uses:
  // 1 ≤ n ≤ kMaxFixedDof joints; k1, k2, KP, KD of length n and a of length
  // n(n+1)/2; k1, k2, KP positive and KD non-negative (as the 2-joint reader
  // takes them; the paper's K_D2 is 1), all finite; Md symmetric positive
  // definite; for the hybrid T_C positive, t1 non-negative, β positive when
  // set. Values only (Jet derivative parts are not looked at). *error as
  // every IsValid of the library's: "<field>: <rule>", a rule about the
  // field's value ending ", got <value>". Whether n is the chain's the laws
  // check (std::invalid_argument); they are per-step and do not call this:
  // a caller that runs them calls it once, on entry.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// The 2-joint gains of controllers.h as n = 2 chain gains (K1, K2, K_P, K_D
// diagonals, a = [a1, a2, a3], T_C, t1, β).
template <typename T>
ChainControllerParams<T> ToChainParams(const ControllerParams<T>& c);

// CastGains<T>(params) of controllers.h casts these gains too.

// The gains' values (Jet derivative parts dropped).
template <typename T>
ChainControllerParams<double> GainValues(const ChainControllerParams<T>& c);

// ChainControllerParams<T>::IsValid on the values (src/model/chain_laws.cc):
// *error as every IsValid of the library's ("pch/KP/2: pch/KP must be
// positive and finite, got 0.0").
bool ChainControllerParamsValid(const ChainControllerParams<double>& c, std::string* error, std::string* field);

// qd(t), q̇d(t), q̈d(t): rad (m for a prismatic joint), per joint.
struct ChainReferenceSample {
  JointVector<double> qd, dqd, ddqd;
};

inline ChainReferenceSample ToChainReference(const ReferenceSample& ref) {
  ChainReferenceSample out;
  out.qd = ref.qd;
  out.dqd = ref.dqd;
  out.ddqd = ref.ddqd;
  return out;
}

template <typename T>
struct ChainControllerInput {
  JointVector<T> q, dq;
  ChainReferenceSample ref;
};

// What the laws need of the controller's model at (q, q̇).
template <typename T>
struct ChainModelTerms {
  JointMatrix<T> M;         // M(q), kg·m² (kg for a prismatic joint)
  JointMatrix<T> M_factor;  // L, lower triangular, M = L Lᵀ (for M⁻¹ in the PCH law)
  JointVector<T> bias;      // C(q, q̇) q̇ + g(q), N·m (N)
  JointVector<T> dHdq;      // (∂H/∂q)_k = −½ q̇ᵀ (∂M/∂q_k) q̇ + g_k(q), N·m (N)
};

// The terms of the controller's model (chain, gravity in the root frame, m/s²)
// that the law `type` needs: M and the bias for backstepping, M, its factor
// and ∂H/∂q for PCH, all four for the hybrid (the default).
template <typename S, typename T>
ChainModelTerms<T> EvaluateChainModel(const ChainTpl<S>& chain, const JointVector<T>& q, const JointVector<T>& dq,
                                      const typename ChainTpl<S>::Vector3& gravity,
                                      ControllerType type = ControllerType::kHybrid);

// paper Eq. (21) with g(q); `terms` = EvaluateChainModel(...) of the controller's model.
template <typename T, typename G>
JointVector<Promoted<T, G>> ChainBacksteppingTorque(const ChainModelTerms<T>& terms,
                                                    const ChainBacksteppingGains<G>& g,
                                                    const ChainControllerInput<T>& in);

// paper Eq. (10), matrix form, with g(q) in ∂H/∂q; `terms` as above.
template <typename T, typename G>
JointVector<Promoted<T, G>> ChainPchTorque(const ChainModelTerms<T>& terms, const ChainPchGains<G>& g,
                                           const ChainControllerInput<T>& in);

// The controller law at time t; `t1` is the blend start in force (paper
// Eq. (25), possibly re-triggered by β; its scalar B as S in controllers.h).
template <typename T, typename G, typename B = double>
JointVector<Promoted<T, G>> ChainControllerTorque(const ChainModelTerms<T>& terms, const ChainControllerParams<G>& c,
                                                  double t, const B& t1, const ChainControllerInput<T>& in);

// The same from the controller's chain and gravity (the terms evaluated here).
template <typename S, typename T>
JointVector<T> ChainBacksteppingTorque(const ChainTpl<S>& chain, const typename ChainTpl<S>::Vector3& gravity,
                                       const ChainBacksteppingGains<T>& g, const ChainControllerInput<T>& in);
template <typename S, typename T>
JointVector<T> ChainPchTorque(const ChainTpl<S>& chain, const typename ChainTpl<S>::Vector3& gravity,
                              const ChainPchGains<T>& g, const ChainControllerInput<T>& in);
template <typename S, typename T, typename B = double>
JointVector<T> ChainControllerTorque(const ChainTpl<S>& chain, const typename ChainTpl<S>::Vector3& gravity,
                                     const ChainControllerParams<T>& c, double t, const B& t1,
                                     const ChainControllerInput<T>& in);

// ---------------------------------------------------------------------------

namespace chain_laws_internal {

// n with n(n+1)/2 = entries, or −1.
inline int MdDof(Eigen::Index entries) {
  for (int n = 1; n <= kMaxFixedDof; ++n) {
    if (MdEntryCount(n) == entries) return n;
  }
  return -1;
}

inline void CheckLength(Eigen::Index size, int n, const char* what) {
  if (size != n) {
    throw std::invalid_argument(std::string("chain laws: ") + what + " has " + std::to_string(size) +
                                " entries for a chain of " + std::to_string(n) + " joints");
  }
}

inline void CheckInput(Eigen::Index q, Eigen::Index dq, const ChainReferenceSample& ref, int n) {
  CheckLength(q, n, "q");
  CheckLength(dq, n, "dq");
  CheckLength(ref.qd.size(), n, "qd");
  CheckLength(ref.dqd.size(), n, "dqd");
  CheckLength(ref.ddqd.size(), n, "ddqd");
}

// L with A = L Lᵀ (Cholesky–Banachiewicz), the upper triangle zero. An A that
// is not positive definite gives NaN entries (the square root of a
// non-positive pivot), which the caller's finiteness checks see.
template <typename T>
JointMatrix<T> CholeskyFactor(const JointMatrix<T>& A) {
  using std::sqrt;
  const int n = static_cast<int>(A.rows());
  JointMatrix<T> L(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      T sum = A(i, j);
      for (int k = 0; k < j; ++k) sum -= L(i, k) * L(j, k);
      L(i, j) = i == j ? sqrt(sum) : sum / L(j, j);
    }
    for (int j = i + 1; j < n; ++j) L(i, j) = T(0.0);
  }
  return L;
}

// x with L Lᵀ x = b: forward, then backward substitution.
template <typename L_, typename R>
JointVector<R> CholeskySolve(const JointMatrix<L_>& L, JointVector<R> b) {
  const int n = static_cast<int>(L.rows());
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) b(i) -= L(i, k) * b(k);
    b(i) /= L(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {
    for (int k = i + 1; k < n; ++k) b(i) -= L(k, i) * b(k);
    b(i) /= L(i, i);
  }
  return b;
}

// A x with the scalar R of the product (loops: no product temporaries).
template <typename R, typename A_, typename X>
JointVector<R> Multiply(const JointMatrix<A_>& A, const JointVector<X>& x) {
  const int n = static_cast<int>(A.rows());
  JointVector<R> y(n);
  for (int i = 0; i < n; ++i) {
    R sum = R(A(i, 0) * x(0));
    for (int j = 1; j < n; ++j) sum += A(i, j) * x(j);
    y(i) = sum;
  }
  return y;
}

}  // namespace chain_laws_internal

template <typename T>
JointMatrix<T> ChainPchGains<T>::Md() const {
  const int n = chain_laws_internal::MdDof(a.size());
  if (n < 0) {
    throw std::invalid_argument("chain laws: a has " + std::to_string(a.size()) +
                                " entries, not n(n+1)/2 for n = 1.." + std::to_string(kMaxFixedDof));
  }
  JointMatrix<T> m(n, n);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j, ++k) {
      m(i, j) = a(k);
      m(j, i) = a(k);
    }
  }
  return m;
}

template <typename T>
bool IsMdPositiveDefinite(const ChainPchGains<T>& pch) {
  const int n = chain_laws_internal::MdDof(pch.a.size());
  if (n < 0) return false;
  JointMatrix<double> Md(n, n);
  const JointMatrix<T> m = pch.Md();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) Md(i, j) = Value(m(i, j));
  }
  const JointMatrix<double> L = chain_laws_internal::CholeskyFactor(Md);
  for (int i = 0; i < n; ++i) {
    if (!(L(i, i) > 0.0) || !std::isfinite(L(i, i))) return false;
  }
  return true;
}

template <typename T>
bool ChainControllerParams<T>::IsValid(std::string* error, std::string* field) const {
  if constexpr (std::is_same_v<T, double>) {
    return ChainControllerParamsValid(*this, error, field);
  } else {
    return ChainControllerParamsValid(GainValues(*this), error, field);
  }
}

template <typename T>
ChainControllerParams<double> GainValues(const ChainControllerParams<T>& c) {
  const auto values = [](const auto& v) {
    JointVector<double> out(v.size());
    for (Eigen::Index i = 0; i < v.size(); ++i) out(i) = Value(v(i));
    return out;
  };
  ChainControllerParams<double> out;
  out.type = c.type;
  out.backstepping.k1 = values(c.backstepping.k1);
  out.backstepping.k2 = values(c.backstepping.k2);
  out.pch.KP = values(c.pch.KP);
  out.pch.KD = values(c.pch.KD);
  out.pch.a.resize(c.pch.a.size());
  for (Eigen::Index k = 0; k < c.pch.a.size(); ++k) out.pch.a(k) = Value(c.pch.a(k));
  out.T_C = Value(c.T_C);
  out.t1 = c.t1;
  out.beta = c.beta;
  return out;
}

template <typename T>
ChainControllerParams<T> ToChainParams(const ControllerParams<T>& c) {
  ChainControllerParams<T> out;
  out.type = c.type;
  out.backstepping.k1 = c.backstepping.k1;
  out.backstepping.k2 = c.backstepping.k2;
  out.pch.KP = c.pch.KP;
  out.pch.KD = c.pch.KD;
  out.pch.a = c.pch.a;
  out.T_C = c.T_C;
  out.t1 = c.t1;
  out.beta = c.beta;
  return out;
}

template <typename S, typename T>
ChainModelTerms<T> EvaluateChainModel(const ChainTpl<S>& chain, const JointVector<T>& q, const JointVector<T>& dq,
                                      const typename ChainTpl<S>::Vector3& gravity, ControllerType type) {
  ChainModelTerms<T> terms;
  const bool pch = type != ControllerType::kBackstepping, backstepping = type != ControllerType::kPch;
  RigidBodyTerms(chain, q, dq, gravity, &terms.M, backstepping ? &terms.bias : nullptr, pch ? &terms.dHdq : nullptr);
  if (pch) terms.M_factor = chain_laws_internal::CholeskyFactor(terms.M);
  return terms;
}

template <typename T, typename G>
JointVector<Promoted<T, G>> ChainBacksteppingTorque(const ChainModelTerms<T>& terms,
                                                    const ChainBacksteppingGains<G>& g,
                                                    const ChainControllerInput<T>& in) {
  using R = Promoted<T, G>;
  using chain_laws_internal::CheckLength;
  const int n = static_cast<int>(terms.M.rows());
  chain_laws_internal::CheckInput(in.q.size(), in.dq.size(), in.ref, n);
  CheckLength(terms.bias.size(), n, "the terms' C(q, dq) dq + g(q) (evaluated for PCH only?)");
  CheckLength(g.k1.size(), n, "k1");
  CheckLength(g.k2.size(), n, "k2");
  // v = −K2 e2 + ẋ2d, per joint (K1, K2 diagonal).
  JointVector<R> v(n);
  for (int i = 0; i < n; ++i) {
    const T e1 = in.q(i) - in.ref.qd(i);
    const R x2d = -g.k1(i) * e1 + in.ref.dqd(i);
    const R e2 = in.dq(i) - x2d;
    const R dx2d = -g.k1(i) * (in.dq(i) - in.ref.dqd(i)) + in.ref.ddqd(i);
    v(i) = -g.k2(i) * e2 + dx2d;
  }
  JointVector<R> tau = chain_laws_internal::Multiply<R>(terms.M, v);
  for (int i = 0; i < n; ++i) tau(i) += terms.bias(i);
  return tau;
}

template <typename T, typename G>
JointVector<Promoted<T, G>> ChainPchTorque(const ChainModelTerms<T>& terms, const ChainPchGains<G>& g,
                                           const ChainControllerInput<T>& in) {
  using R = Promoted<T, G>;
  using chain_laws_internal::CheckLength;
  const int n = static_cast<int>(terms.M.rows());
  chain_laws_internal::CheckInput(in.q.size(), in.dq.size(), in.ref, n);
  CheckLength(terms.M_factor.rows(), n, "the terms' factor of M (evaluated for backstepping only?)");
  CheckLength(terms.dHdq.size(), n, "the terms' dH/dq (evaluated for backstepping only?)");
  CheckLength(g.KP.size(), n, "KP");
  CheckLength(g.KD.size(), n, "KD");
  CheckLength(g.a.size(), MdEntryCount(n), "a (Md's upper triangle, n(n+1)/2)");
  const JointMatrix<G> Md = g.Md();
  const JointMatrix<G> Md_factor = chain_laws_internal::CholeskyFactor(Md);
  // P = Md M⁻¹ K_P e (K_P from the right) and D = K_D Md⁻¹ M ė (K_D from the left).
  JointVector<R> KPe(n);
  JointVector<T> de(n);
  for (int i = 0; i < n; ++i) {
    KPe(i) = g.KP(i) * (in.q(i) - in.ref.qd(i));
    de(i) = in.dq(i) - in.ref.dqd(i);
  }
  const JointVector<R> Minv_KPe = chain_laws_internal::CholeskySolve(terms.M_factor, KPe);
  const JointVector<R> P = chain_laws_internal::Multiply<R>(Md, Minv_KPe);
  const JointVector<R> Mde = chain_laws_internal::Multiply<R>(terms.M, de);
  const JointVector<R> Md_inv_Mde = chain_laws_internal::CholeskySolve(Md_factor, Mde);
  JointVector<R> tau(n);
  for (int i = 0; i < n; ++i) tau(i) = -P(i) - g.KD(i) * Md_inv_Mde(i) + terms.dHdq(i);
  return tau;
}

template <typename T, typename G, typename B>
JointVector<Promoted<T, G>> ChainControllerTorque(const ChainModelTerms<T>& terms, const ChainControllerParams<G>& c,
                                                  double t, const B& t1, const ChainControllerInput<T>& in) {
  using R = Promoted<T, G>;
  switch (c.type) {
    case ControllerType::kBackstepping:
      return ChainBacksteppingTorque(terms, c.backstepping, in);
    case ControllerType::kPch:
      return ChainPchTorque(terms, c.pch, in);
    case ControllerType::kHybrid:
      break;
  }
  // paper Eq. (26); before t1 the PCH term has zero weight and is not evaluated.
  if (t < Value(t1)) return ChainBacksteppingTorque(terms, c.backstepping, in);
  const G c_bs = BacksteppingWeight(c.T_C, t, t1);
  const JointVector<R> tau_bs = ChainBacksteppingTorque(terms, c.backstepping, in);
  const JointVector<R> tau_pch = ChainPchTorque(terms, c.pch, in);
  JointVector<R> tau(tau_bs.size());
  for (int i = 0; i < tau.size(); ++i) tau(i) = c_bs * tau_bs(i) + (G(1.0) - c_bs) * tau_pch(i);
  return tau;
}

template <typename S, typename T>
JointVector<T> ChainBacksteppingTorque(const ChainTpl<S>& chain, const typename ChainTpl<S>::Vector3& gravity,
                                       const ChainBacksteppingGains<T>& g, const ChainControllerInput<T>& in) {
  return ChainBacksteppingTorque<T, T>(EvaluateChainModel(chain, in.q, in.dq, gravity, ControllerType::kBackstepping),
                                       g, in);
}

template <typename S, typename T>
JointVector<T> ChainPchTorque(const ChainTpl<S>& chain, const typename ChainTpl<S>::Vector3& gravity,
                              const ChainPchGains<T>& g, const ChainControllerInput<T>& in) {
  return ChainPchTorque<T, T>(EvaluateChainModel(chain, in.q, in.dq, gravity, ControllerType::kPch), g, in);
}

template <typename S, typename T, typename B>
JointVector<T> ChainControllerTorque(const ChainTpl<S>& chain, const typename ChainTpl<S>::Vector3& gravity,
                                     const ChainControllerParams<T>& c, double t, const B& t1,
                                     const ChainControllerInput<T>& in) {
  return ChainControllerTorque<T, T, B>(EvaluateChainModel(chain, in.q, in.dq, gravity, c.type), c, t, t1, in);
}

}  // namespace scaratune
