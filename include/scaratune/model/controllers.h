// The paper's three control laws, templated on the scalar type so that the
// gains (and T_C) can carry ceres::Jet derivatives.
//  - backstepping, paper Eq. (21) for a general reference (docs/explanation/model-and-laws.md);
//  - PCH, paper Eq. (10) in its matrix form (docs/explanation/model-and-laws.md):
//      tau = −Md M^{-1} K_P (q − qd) − K_D Md^{-1} M (dq − dqd) + dH/dq;
//  - hybrid, paper Eqs. (25)–(26): tau = c_PCH tau_PCH + c_BS tau_BS with
//      c_BS = exp(−(t − t1)/T_C), c_PCH = 1 − c_BS for t ≥ t1, c_BS = 1 before.
// Any gain left out of a spec takes the paper's value (the defaults below).
#pragma once

#include <optional>
#include <string>

#include "scaratune/model/model.h"
#include "scaratune/model/reference.h"

namespace scaratune {

enum class ControllerType { kBackstepping, kPch, kHybrid };
const char* ToString(ControllerType type);
bool FromString(const std::string& name, ControllerType* type);

template <typename T>
struct BacksteppingGains {
  Vec2<T> k1 = Vec2<T>(T(1000.0), T(1000.0));      // 1/s, K1 = diag(k1)
  Vec2<T> k2 = Vec2<T>(T(200000.0), T(200000.0));  // 1/s, K2 = diag(k2)
};

template <typename T>
struct PchGains {
  Vec2<T> KP = Vec2<T>(T(200000.0), T(20000.0));  // K_P = diag(K_P_PCH1, K_P_PCH2)
  Vec2<T> KD = Vec2<T>(T(10000.0), T(1.0));       // K_D = diag(K_D_PCH1, K_D_PCH2)
  Eigen::Matrix<T, 3, 1> a = Eigen::Matrix<T, 3, 1>(T(0.05), T(0.0001), T(0.0001));  // Md = [[a1, a2], [a2, a3]]

  Mat2<T> Md() const {
    Mat2<T> m;
    m << a(0), a(1), a(1), a(2);
    return m;
  }
};

// Md = [[a1, a2], [a2, a3]] is symmetric positive definite iff a1 > 0 and
// a1 a3 − a2² > 0 (Sylvester's criterion).
template <typename T>
bool IsMdPositiveDefinite(const PchGains<T>& pch) {
  const double a1 = Value(pch.a(0)), a2 = Value(pch.a(1)), a3 = Value(pch.a(2));
  return a1 > 0.0 && a1 * a3 - a2 * a2 > 0.0;
}

template <typename T>
struct ControllerParams {
  ControllerType type = ControllerType::kHybrid;
  BacksteppingGains<T> backstepping;
  PchGains<T> pch;
  T T_C = T(0.3);               // s, coordination time
  double t1 = 0.0001;           // s, blend start
  std::optional<double> beta;   // rad, optional re-trigger threshold
};

// The same controller with gains of another scalar type (derivative parts zero):
// for ControllerParams and the n-joint ChainControllerParams (chain_laws.h), whose
// members have the same names.
template <typename T, template <typename> class Params>
Params<T> CastGains(const Params<double>& c) {
  Params<T> out;
  out.type = c.type;
  out.backstepping.k1 = c.backstepping.k1.template cast<T>();
  out.backstepping.k2 = c.backstepping.k2.template cast<T>();
  out.pch.KP = c.pch.KP.template cast<T>();
  out.pch.KD = c.pch.KD.template cast<T>();
  out.pch.a = c.pch.a.template cast<T>();
  out.T_C = T(c.T_C);
  out.t1 = c.t1;
  out.beta = c.beta;
  return out;
}

template <typename T>
struct ControllerInput {
  Vec2<T> q, dq;
  ReferenceSample ref;
};

// paper Eq. (21); `terms` = EvaluateModel(model, in.q, in.dq) of the controller's model.
// The state scalar T and the gain scalar G may differ (double state, Jet gains:
// the torque's derivatives with respect to the gains at a fixed state).
template <typename T, typename G>
Vec2<Promoted<T, G>> BacksteppingTorque(const ModelTerms<T>& terms, const BacksteppingGains<G>& g,
                                        const ControllerInput<T>& in) {
  using R = Promoted<T, G>;
  const Vec2<T> e1 = in.q - in.ref.qd.template cast<T>();
  const Vec2<R> x2d = -g.k1.cwiseProduct(e1) + in.ref.dqd.template cast<T>();
  const Vec2<R> e2 = in.dq - x2d;
  const Vec2<R> dx2d = -g.k1.cwiseProduct(in.dq - in.ref.dqd.template cast<T>()) + in.ref.ddqd.template cast<T>();
  Vec2<R> tau = terms.M * (-g.k2.cwiseProduct(e2) + dx2d) + terms.C * in.dq;
  if (terms.has_gravity) tau += terms.g.template cast<R>();  // + g(q): a robot's gravity compensated
  return tau;
}

template <typename T>
Vec2<T> BacksteppingTorque(ModelType model, const BacksteppingGains<T>& g, const ControllerInput<T>& in) {
  return BacksteppingTorque<T>(EvaluateModel(model, in.q, in.dq), g, in);
}

// paper Eq. (10), matrix form; `terms` and the scalars as for BacksteppingTorque.
template <typename T, typename G>
Vec2<Promoted<T, G>> PchTorque(const ModelTerms<T>& terms, const PchGains<G>& g, const ControllerInput<T>& in) {
  using R = Promoted<T, G>;
  const Mat2<G> Md = g.Md();
  const Vec2<T> e = in.q - in.ref.qd.template cast<T>();
  const Vec2<T> de = in.dq - in.ref.dqd.template cast<T>();
  const Vec2<R> p_term = Md * (terms.Minv * g.KP.cwiseProduct(e));
  const Vec2<R> d_term = g.KD.cwiseProduct(Inverse2<G>(Md) * (terms.M * de));
  return -p_term - d_term + terms.dHdq;
}

template <typename T>
Vec2<T> PchTorque(ModelType model, const PchGains<T>& g, const ControllerInput<T>& in) {
  return PchTorque<T>(EvaluateModel(model, in.q, in.dq), g, in);
}

// Coordination weight c_BS(t) of paper Eq. (25); c_PCH = 1 − c_BS. The blend
// start t1 is a Jet (of the gains' scalar) after a β re-trigger, whose time
// moves with the gains (simulator.h).
template <typename T, typename S = double>
T BacksteppingWeight(const T& T_C, double t, const S& t1) {
  using std::exp;
  if (t < Value(t1)) return T(1.0);
  return exp(-(t - t1) / T_C);
}

// The controller law at time t; `t1` is the blend start in force (paper
// Eq. (25), possibly re-triggered by β).
// `terms` = EvaluateModel(model, in.q, in.dq) of the controller's model; the
// scalars as for BacksteppingTorque.
template <typename T, typename G, typename S = double>
Vec2<Promoted<T, G>> ControllerTorque(const ModelTerms<T>& terms, const ControllerParams<G>& c, double t, const S& t1,
                                      const ControllerInput<T>& in) {
  switch (c.type) {
    case ControllerType::kBackstepping:
      return BacksteppingTorque(terms, c.backstepping, in);
    case ControllerType::kPch:
      return PchTorque(terms, c.pch, in);
    case ControllerType::kHybrid:
      break;
  }
  // paper Eq. (26); before t1 the PCH term has zero weight and is not evaluated.
  if (t < Value(t1)) return BacksteppingTorque(terms, c.backstepping, in);
  const G c_bs = BacksteppingWeight(c.T_C, t, t1);
  return c_bs * BacksteppingTorque(terms, c.backstepping, in) + (G(1.0) - c_bs) * PchTorque(terms, c.pch, in);
}

template <typename T, typename S = double>
Vec2<T> ControllerTorque(ModelType model, const ControllerParams<T>& c, double t, const S& t1,
                         const ControllerInput<T>& in) {
  return ControllerTorque<T>(EvaluateModel(model, in.q, in.dq), c, t, t1, in);
}

}  // namespace scaratune
