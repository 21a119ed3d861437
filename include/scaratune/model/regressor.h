// The inverse-dynamics regressor of a serial chain (chain.h): the joint
// torques are linear in the bodies' inertial parameters and in the joints'
// friction coefficients,
//     τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + Fv q̇ + Fc tanh(q̇ / v_s) = Y(q, q̇, q̈) π,
// (Atkeson, An, Hollerbach, "Estimation of inertial parameters of manipulator
// loads and links", IJRR 5(3), 1986; Featherstone, RBDA 2008, §5.3 and the
// body-frame form of Pinocchio's computeJointTorqueRegressor).
//
// The standard parameters π, in this order (column order of Y):
//  - for each moving body i (root to tip), 10 numbers in body i's frame:
//      m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz
//    i.e. the mass, the first moment h = m c, and the rotational inertia Ī_O
//    about the body frame's origin (the joint's child frame, not the centre of
//    mass): Ī_O = Ī_c + m (|c|² 1 − c cᵀ), packed lower-triangular row by row
//    (Pinocchio's Inertia::toDynamicParameters order);
//  - then, if RegressorOptions::viscous_friction, Fv_j for every joint j
//    (N·m·s/rad or N·s/m), then, if coulomb_friction, Fc_j (N·m or N), with the
//    sign of q̇ smoothed as the plant smooths it (PlantOptions::coulomb_velocity,
//    model.h): Fc tanh(q̇ / v_s).
// Parameter names are "<link>.<m|mx|...|Izz>" and "<joint>.<Fv|Fc>", with the
// URDF's link and joint names (chain.bodies[i].link, chain.joints[j].name).
//
// Why inertia about the body origin: τ is linear in (m, h, Ī_O), not in
// (m, c, Ī_c). ChainParameters and WithParameters convert between a chain and π
// (friction from and to the joints' URDF <dynamics damping, friction>).
//
// Derivation of Y (body i's spatial force f_i = I_i a_i + v_i ×* I_i v_i is
// linear in its 10 parameters, f_i = A(v_i, a_i) π_i; RBDA eq. (5.9)): with
// ω, v_O the body's velocity, α, a_O its spatial acceleration (gravity as the
// base acceleration −a_g, as in InverseDynamics) and b = a_O + ω × v_O the
// classical acceleration of the origin,
//     m:         n = 0,            f = b
//     h = e_k:   n = e_k × b,      f = α × e_k + ω × (ω × e_k)
//     Ī_O = E_k: n = E_k α + ω × (E_k ω),  f = 0
// and τ_j = S_jᵀ Σ_{i ≥ j} jX_i* f_i, so block (j, i) of Y is S_jᵀ jX_i* A_i:
// each body's ten columns are carried down the chain to the root.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "scaratune/core/scalar.h"
#include "scaratune/model/chain.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/spatial.h"

namespace scaratune {

inline constexpr int kParametersPerBody = 10;

// "m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz" for k = 0..9.
const char* InertialParameterName(int k);

// Which friction columns Y carries, and the Coulomb smoothing.
struct RegressorOptions {
  bool viscous_friction = true;    // Fv_j q̇_j
  bool coulomb_friction = true;    // Fc_j tanh(q̇_j / coulomb_velocity)
  double coulomb_velocity = 0.01;  // v_s, rad/s or m/s: PlantOptions' default

  // coulomb_velocity positive and finite (when coulomb_friction); else false
  // with the reason in *error.
  bool IsValid(std::string* error) const;
};

// Columns of Y: 10 n + (viscous ? n : 0) + (coulomb ? n : 0).
int StandardParameterCount(int dof, const RegressorOptions& options);

// The column names, as above.
std::vector<std::string> StandardParameterNames(const Chain& chain, const RegressorOptions& options);

// Storage of one sample's Y: inline for a fixed-size kMaxDof (≤ 7 joints:
// 7 × 84), on the heap for Eigen::Dynamic.
template <typename T, int kMaxDof = kMaxFixedDof>
using RegressorMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxDof,
                                      kMaxDof == Eigen::Dynamic ? Eigen::Dynamic : (kParametersPerBody + 2) * kMaxDof>;

// Y(q, q̇, q̈) written into *Y (dof rows, StandardParameterCount columns; it
// may be a row block of a larger matrix, e.g. a log's stacked regressor).
// gravity a_g in the root frame (m/s²). Throws std::invalid_argument for
// vectors of the wrong length, a chain longer than kMaxDof, or *Y of the wrong
// size. T is double or ceres::Jet (derivatives with respect to the state).
template <typename T, int kMaxDof, typename Derived>
void JointTorqueRegressor(const Chain& chain, const JointVector<T, kMaxDof>& q, const JointVector<T, kMaxDof>& dq,
                          const JointVector<T, kMaxDof>& ddq, const Eigen::Vector3d& gravity,
                          const RegressorOptions& options, Eigen::MatrixBase<Derived>* Y);

// The same, returned.
template <typename T, int kMaxDof>
RegressorMatrix<T, kMaxDof> JointTorqueRegressor(const Chain& chain, const JointVector<T, kMaxDof>& q,
                                                 const JointVector<T, kMaxDof>& dq, const JointVector<T, kMaxDof>& ddq,
                                                 const Eigen::Vector3d& gravity, const RegressorOptions& options = {});

// π of a chain (friction from joints[j].damping and joints[j].friction).
template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, 1> ChainParameters(const ChainTpl<S>& chain, const RegressorOptions& options = {});

// The chain with its inertial parameters (and friction, if the options carry
// it) replaced by π: c = h / m, Ī_c = Ī_O − m (|c|² 1 − c cᵀ). Throws
// std::invalid_argument, naming the link, when a mass is not positive (no
// centre of mass), or when π has the wrong length. The result need not be
// physically valid (check Chain::IsValid): π from a fit may break the
// triangle inequality.
template <typename S>
ChainTpl<S> WithParameters(const ChainTpl<S>& chain, const Eigen::Matrix<S, Eigen::Dynamic, 1>& pi,
                           const RegressorOptions& options = {});

// ---------------------------------------------------------------------------

namespace regressor_internal {

using spatial::Force;
using spatial::Motion;
using spatial::Vec3;

// E_k ω for the unit symmetric E_k of inertia entry k in the packing order
// Ixx, Ixy, Iyy, Ixz, Iyz, Izz: ones at (row, column) and (column, row).
template <typename T>
Vec3<T> UnitInertiaTimes(int k, const Vec3<T>& w) {
  static constexpr int kRow[6] = {0, 1, 1, 2, 2, 2};
  static constexpr int kColumn[6] = {0, 0, 1, 0, 1, 2};
  const int r = kRow[k], c = kColumn[k];
  Vec3<T> out = Vec3<T>::Zero();
  out(r) = w(c);
  if (r != c) out(c) = w(r);
  return out;
}

// A(v, a): the body's spatial force per unit of each of its 10 parameters.
template <typename T>
void BodyForceColumns(const Motion<T>& v, const Motion<T>& a, Force<T> (&A)[kParametersPerBody]) {
  const Vec3<T>& w = v.w;
  const Vec3<T> b = a.v + spatial::Cross(w, v.v);
  A[0] = {Vec3<T>::Zero(), b};
  for (int k = 0; k < 3; ++k) {
    Vec3<T> e = Vec3<T>::Zero();
    e(k) = T(1.0);
    A[1 + k] = {spatial::Cross(e, b), Vec3<T>(spatial::Cross(a.w, e) + spatial::Cross(w, spatial::Cross(w, e)))};
  }
  for (int k = 0; k < 6; ++k) {
    A[4 + k] = {Vec3<T>(UnitInertiaTimes(k, a.w) + spatial::Cross(w, UnitInertiaTimes(k, w))), Vec3<T>::Zero()};
  }
}

}  // namespace regressor_internal

template <typename T, int kMaxDof, typename Derived>
void JointTorqueRegressor(const Chain& chain, const JointVector<T, kMaxDof>& q, const JointVector<T, kMaxDof>& dq,
                          const JointVector<T, kMaxDof>& ddq, const Eigen::Vector3d& gravity,
                          const RegressorOptions& options, Eigen::MatrixBase<Derived>* Y) {
  using namespace rbd_internal;  // NOLINT: the steps of rigid_body_dynamics_impl.h
  using regressor_internal::BodyForceColumns;
  CheckSizes<double, kMaxDof>(chain, {q.size(), dq.size(), ddq.size()}, "JointTorqueRegressor");
  const int n = chain.dof();
  if (Y->rows() != n || Y->cols() != StandardParameterCount(n, options)) {
    throw std::invalid_argument("JointTorqueRegressor: a " + std::to_string(Y->rows()) + " x " +
                                std::to_string(Y->cols()) + " output for " + std::to_string(n) + " joints and " +
                                std::to_string(StandardParameterCount(n, options)) + " parameters");
  }
  Y->setZero();
  // Step 1: the joint transforms.
  BodyArray<Pose<T>, kMaxDof> X(n);
  JointPoses(chain, q, &X);
  // Step 2: the forward pass of RNEA (Table 5.1), v_i and a_i, from v_0 = 0, a_0 = −a_g.
  Motion<T> v{Vec3<T>::Zero(), Vec3<T>::Zero()};
  Motion<T> a{Vec3<T>::Zero(), -Cast<T>(gravity)};
  for (int i = 0; i < n; ++i) {
    const ChainJoint& joint = chain.joints[static_cast<std::size_t>(i)];
    const Motion<T> vJ = JointMotion(joint, dq(i));
    v = spatial::MotionToChild(X[i], v) + vJ;
    a = spatial::MotionToChild(X[i], a) + JointMotion(joint, ddq(i)) + spatial::Cross(v, vJ);
    // Step 3: body i's ten force columns, carried to each joint j ≤ i.
    Force<T> A[kParametersPerBody];
    BodyForceColumns(v, a, A);
    for (int j = i; j >= 0; --j) {
      const ChainJoint& joint_j = chain.joints[static_cast<std::size_t>(j)];
      for (int k = 0; k < kParametersPerBody; ++k) {
        (*Y)(j, kParametersPerBody * i + k) = JointForce(joint_j, A[k]);
        if (j > 0) A[k] = spatial::ForceToParent(X[j], A[k]);
      }
    }
  }
  // Step 4: friction, one column per joint and kind.
  using std::tanh;
  int column = kParametersPerBody * n;
  if (options.viscous_friction) {
    for (int j = 0; j < n; ++j) (*Y)(j, column++) = dq(j);
  }
  if (options.coulomb_friction) {
    for (int j = 0; j < n; ++j) (*Y)(j, column++) = tanh(dq(j) / options.coulomb_velocity);
  }
}

template <typename T, int kMaxDof>
RegressorMatrix<T, kMaxDof> JointTorqueRegressor(const Chain& chain, const JointVector<T, kMaxDof>& q,
                                                 const JointVector<T, kMaxDof>& dq, const JointVector<T, kMaxDof>& ddq,
                                                 const Eigen::Vector3d& gravity, const RegressorOptions& options) {
  RegressorMatrix<T, kMaxDof> Y(chain.dof(), StandardParameterCount(chain.dof(), options));
  JointTorqueRegressor(chain, q, dq, ddq, gravity, options, &Y);
  return Y;
}

template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, 1> ChainParameters(const ChainTpl<S>& chain, const RegressorOptions& options) {
  const int n = chain.dof();
  Eigen::Matrix<S, Eigen::Dynamic, 1> pi(StandardParameterCount(n, options));
  for (int i = 0; i < n; ++i) {
    const BodyInertiaTpl<S>& body = chain.bodies[static_cast<std::size_t>(i)];
    const spatial::Inertia<S> I = spatial::BodySpatialInertia<S>(body.mass, body.com, body.inertia);
    const int o = kParametersPerBody * i;
    pi(o) = I.m;
    pi.template segment<3>(o + 1) = I.h;
    pi(o + 4) = I.I(0, 0);
    pi(o + 5) = I.I(1, 0);
    pi(o + 6) = I.I(1, 1);
    pi(o + 7) = I.I(2, 0);
    pi(o + 8) = I.I(2, 1);
    pi(o + 9) = I.I(2, 2);
  }
  int column = kParametersPerBody * n;
  if (options.viscous_friction) {
    for (int j = 0; j < n; ++j) pi(column++) = S(chain.joints[static_cast<std::size_t>(j)].damping);
  }
  if (options.coulomb_friction) {
    for (int j = 0; j < n; ++j) pi(column++) = S(chain.joints[static_cast<std::size_t>(j)].friction);
  }
  return pi;
}

template <typename S>
ChainTpl<S> WithParameters(const ChainTpl<S>& chain, const Eigen::Matrix<S, Eigen::Dynamic, 1>& pi,
                           const RegressorOptions& options) {
  const int n = chain.dof();
  if (pi.size() != StandardParameterCount(n, options)) {
    throw std::invalid_argument("WithParameters: " + std::to_string(pi.size()) + " parameters for a chain of " +
                                std::to_string(n) + " joints, which has " +
                                std::to_string(StandardParameterCount(n, options)));
  }
  ChainTpl<S> out = chain;
  for (int i = 0; i < n; ++i) {
    BodyInertiaTpl<S>& body = out.bodies[static_cast<std::size_t>(i)];
    const int o = kParametersPerBody * i;
    const S m = pi(o);
    if (!(Value(m) > 0.0)) {
      throw std::invalid_argument("WithParameters: link '" + body.link + "': mass " + std::to_string(Value(m)) +
                                  " kg is not positive, so it has no centre of mass");
    }
    const typename ChainTpl<S>::Vector3 c = pi.template segment<3>(o + 1) / m;
    typename ChainTpl<S>::Matrix3 I_O;
    I_O << pi(o + 4), pi(o + 5), pi(o + 7), pi(o + 5), pi(o + 6), pi(o + 8), pi(o + 7), pi(o + 8), pi(o + 9);
    body.mass = m;
    body.com = c;
    // Parallel axes back to the centre of mass.
    body.inertia = I_O + m * (c * c.transpose());
    body.inertia.diagonal().array() -= m * spatial::Dot(c, c);
  }
  int column = kParametersPerBody * n;
  if (options.viscous_friction) {
    for (int j = 0; j < n; ++j) out.joints[static_cast<std::size_t>(j)].damping = Value(pi(column++));
  }
  if (options.coulomb_friction) {
    for (int j = 0; j < n; ++j) out.joints[static_cast<std::size_t>(j)].friction = Value(pi(column++));
  }
  return out;
}

}  // namespace scaratune
