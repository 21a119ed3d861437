// Rigid-body dynamics of a serial chain (chain.h) on any scalar T: double, or
// ceres::Jet<double, N> for forward-mode derivatives with respect to the
// state. The equation of motion is
//     τ = M(q) q̈ + C(q, q̇) q̇ + g(q)                         (N·m or N per joint)
// with g(q) the torque that holds the arm still against gravity.
//
// Algorithms, after R. Featherstone, "Rigid Body Dynamics Algorithms",
// Springer 2008 (RBDA), in body coordinates with 3D spatial arithmetic
// (spatial.h):
//  - InverseDynamics: the recursive Newton–Euler algorithm, RBDA Table 5.1
//    (with a_0 = −a_g, so gravity is a base acceleration, RBDA §5.3).
//  - BiasForces = C(q, q̇) q̇ + g(q): Table 5.1 with q̈ = 0.
//  - GravityTorques = g(q): Table 5.1 with q̇ = q̈ = 0.
//  - MassMatrix = M(q): the composite-rigid-body algorithm, RBDA Table 6.2.
//  - MassMatrixAndBiasForces: both, sharing the joint transforms (the plant's
//    right-hand side needs both at every step); RigidBodyTerms: any of M, the
//    bias and ∂H/∂q on shared transforms (the chain laws').
//  - dHdq: (∂H/∂q)_k = −½ q̇ᵀ (∂M/∂q_k) q̇ + g_k(q), the last term of the PCH
//    law (paper Eq. (10); for the consistent SCARA it is h (q̇1² + q̇1 q̇2) in
//    row 2). Exact, by an O(n) recursion rather than by differentiating M: in
//    base coordinates the spatial velocity is v_i = Σ_{j≤i} S_j q̇_j and moving
//    joint k turns every S_j, j ≥ k, and every inertia I_i, i ≥ k, by S_k×, so
//    ∂S_j/∂q_k = S_k × S_j and ∂I_i/∂q_k = S_k×* I_i − I_i S_k×. With those,
//    ∂/∂q_k of the kinetic energy ½ Σ v_iᵀ I_i v_i collapses to
//        ½ q̇ᵀ (∂M/∂q_k) q̇ = (v_k × S_k) · h^c_k,
//    h^c_k = Σ_{i≥k} I_i v_i the momentum of the bodies beyond joint k, which
//    the backward pass accumulates (tests: central differences of ½ q̇ᵀ M q̇).
//
// Sizes: q, q̇, q̈ and the results are JointVector / JointMatrix. With the
// default kMaxDof = 7 their storage is inline (no heap), and so is every
// algorithm's workspace: a call allocates nothing. Pass Eigen::VectorX<T>
// (kMaxDof = Eigen::Dynamic) for a longer chain; the workspace is then on the
// heap. A vector of the wrong length, or a chain longer than kMaxDof, throws
// std::invalid_argument.
//
// The chain's scalar S is double (any T) or T itself (a chain cast to Jets,
// for derivatives with respect to link parameters); gravity a_g (m/s², in the
// root link's frame, e.g. (0, 0, −9.81)) is in S.
#pragma once

#include <Eigen/Core>

#include "scaratune/model/chain.h"

namespace scaratune {

inline constexpr int kMaxFixedDof = 7;

template <typename T, int kMaxDof = kMaxFixedDof>
using JointVector = Eigen::Matrix<T, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxDof, 1>;
template <typename T, int kMaxDof = kMaxFixedDof>
using JointMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxDof, kMaxDof>;

// τ = M(q) q̈ + C(q, q̇) q̇ + g(q), RBDA Table 5.1.
template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> InverseDynamics(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                                        const JointVector<T, kMaxDof>& dq, const JointVector<T, kMaxDof>& ddq,
                                        const typename ChainTpl<S>::Vector3& gravity);

// C(q, q̇) q̇ + g(q), RBDA Table 5.1 with q̈ = 0.
template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> BiasForces(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                                   const JointVector<T, kMaxDof>& dq, const typename ChainTpl<S>::Vector3& gravity);

// g(q), RBDA Table 5.1 with q̇ = q̈ = 0.
template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> GravityTorques(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                                       const typename ChainTpl<S>::Vector3& gravity);

// M(q), symmetric positive definite, RBDA Table 6.2.
template <typename S, typename T, int kMaxDof>
JointMatrix<T, kMaxDof> MassMatrix(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q);

// M(q) and C(q, q̇) q̇ + g(q) from one set of joint transforms.
template <typename S, typename T, int kMaxDof>
void MassMatrixAndBiasForces(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                             const JointVector<T, kMaxDof>& dq, const typename ChainTpl<S>::Vector3& gravity,
                             JointMatrix<T, kMaxDof>* M, JointVector<T, kMaxDof>* bias);

// (∂H/∂q)_k = −½ q̇ᵀ (∂M/∂q_k) q̇ + g_k(q), by the recursion above.
template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> dHdq(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                             const JointVector<T, kMaxDof>& dq, const typename ChainTpl<S>::Vector3& gravity);

// Those of M(q), C(q, q̇) q̇ + g(q) and ∂H/∂q that are asked for (non-null),
// from one set of joint transforms (the chain laws' terms at every step),
// each equal to its function's above bit for bit.
template <typename S, typename T, int kMaxDof>
void RigidBodyTerms(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q, const JointVector<T, kMaxDof>& dq,
                    const typename ChainTpl<S>::Vector3& gravity, JointMatrix<T, kMaxDof>* M,
                    JointVector<T, kMaxDof>* bias, JointVector<T, kMaxDof>* dH_dq);

}  // namespace scaratune

#include "scaratune/model/rigid_body_dynamics_impl.h"
