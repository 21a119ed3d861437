// Template bodies of rigid_body_dynamics.h (read that header for the API).
// Each algorithm is a list of named steps: JointPoses (the transforms iX_λ at
// q), then its passes over the bodies.
#pragma once

#include <array>
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "scaratune/model/chain.h"
#include "scaratune/model/spatial.h"

namespace scaratune {
namespace rbd_internal {

using spatial::Force;
using spatial::Inertia;
using spatial::Mat3;
using spatial::Motion;
using spatial::Pose;
using spatial::Vec3;

// Per-body scratch of one call: inline for a fixed kMax, on the heap for Dynamic.
template <typename X, int kMax>
class BodyArray {
 public:
  explicit BodyArray(int /*n*/) {}
  X& operator[](int i) { return items_[static_cast<std::size_t>(i)]; }
  const X& operator[](int i) const { return items_[static_cast<std::size_t>(i)]; }

 private:
  std::array<X, static_cast<std::size_t>(kMax)> items_;
};

template <typename X>
class BodyArray<X, Eigen::Dynamic> {
 public:
  explicit BodyArray(int n) : items_(static_cast<std::size_t>(n)) {}
  X& operator[](int i) { return items_[static_cast<std::size_t>(i)]; }
  const X& operator[](int i) const { return items_[static_cast<std::size_t>(i)]; }

 private:
  std::vector<X> items_;
};

template <typename S, typename T>
void CheckScalars() {
  static_assert(std::is_same<S, double>::value || std::is_same<S, T>::value,
                "the chain's scalar must be double or the state's scalar");
}

// The chain fits the storage and every vector has one entry per joint.
template <typename S, int kMaxDof>
void CheckSizes(const ChainTpl<S>& chain, std::initializer_list<Eigen::Index> sizes, const char* algorithm) {
  const int n = chain.dof();
  if (chain.bodies.size() != chain.joints.size() || n == 0) {
    throw std::invalid_argument(std::string(algorithm) + ": the chain is empty or has not one body per joint");
  }
  if (kMaxDof != Eigen::Dynamic && n > kMaxDof) {
    throw std::invalid_argument(std::string(algorithm) + ": a chain of " + std::to_string(n) +
                                " joints needs Eigen::VectorX (at most " + std::to_string(kMaxDof) +
                                " joints in fixed-size storage)");
  }
  for (Eigen::Index size : sizes) {
    if (size != n) {
      throw std::invalid_argument(std::string(algorithm) + ": a vector of length " + std::to_string(size) +
                                  " for a chain of " + std::to_string(n) + " joints");
    }
  }
}

template <typename T, typename S>
Vec3<T> Cast(const Vec3<S>& v) {
  return v.template cast<T>();
}

template <typename T, typename S>
Inertia<T> Cast(const Inertia<S>& I) {
  return {T(I.m), I.h.template cast<T>(), I.I.template cast<T>()};
}

template <typename S>
Inertia<S> BodyInertiaOf(const BodyInertiaTpl<S>& body) {
  return spatial::BodySpatialInertia<S>(body.mass, body.com, body.inertia);
}

// S_i q̇: the joint's motion subspace (RBDA Table 4.1: revolute (a, 0),
// prismatic (0, a)) times a joint rate, in body i's frame.
template <typename S, typename T>
Motion<T> JointMotion(const ChainJointTpl<S>& joint, const T& rate) {
  if (joint.type == JointType::kRevolute) return {joint.axis * rate, Vec3<T>::Zero()};
  return {Vec3<T>::Zero(), joint.axis * rate};
}

// S_iᵀ f: the joint's share of a force in body i's frame.
template <typename S, typename T>
T JointForce(const ChainJointTpl<S>& joint, const Force<T>& f) {
  return joint.type == JointType::kRevolute ? spatial::Dot(joint.axis, f.n) : spatial::Dot(joint.axis, f.f);
}

// Step 1: X_i, body i's pose in body i−1 at q (chain.h):
// revolute R = R_i Rot(a, q) with Rodrigues' Rot = c 1 + s [a]× + (1 − c) a aᵀ;
// prismatic p = p_i + (R_i a) q.
template <typename S, typename T, int kMax>
void JointPoses(const ChainTpl<S>& chain, const JointVector<T, kMax>& q, BodyArray<Pose<T>, kMax>* X) {
  using std::cos;
  using std::sin;
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJointTpl<S>& joint = chain.joints[static_cast<std::size_t>(i)];
    const Mat3<S>& R0 = joint.origin_rotation;
    Pose<T>& pose = (*X)[i];
    if (joint.type == JointType::kRevolute) {
      const T c = cos(q(i));
      const T s = sin(q(i));
      const Mat3<S> R0a = spatial::Mul(R0, spatial::Skew<S>(joint.axis));
      const Mat3<S> R0aa = spatial::Mul(R0, joint.axis) * joint.axis.transpose();
      pose.R = c * R0 + s * R0a + (T(1.0) - c) * R0aa;
      pose.p = Cast<T>(joint.origin_translation);
    } else {
      pose.R = R0.template cast<T>();
      pose.p = spatial::Mul(R0, joint.axis) * q(i) + joint.origin_translation;
    }
  }
}

// RBDA Table 5.1 on given transforms. q̇ or q̈ may be null (zero), which drops
// the velocity terms (v = 0) or the joint accelerations.
template <typename S, typename T, int kMax>
JointVector<T, kMax> Rnea(const ChainTpl<S>& chain, const BodyArray<Pose<T>, kMax>& X, const JointVector<T, kMax>* dq,
                          const JointVector<T, kMax>* ddq, const Vec3<S>& gravity) {
  const int n = chain.dof();
  BodyArray<Force<T>, kMax> f(n);
  // Forward pass: v_i = iX_λ v_λ + S_i q̇_i, a_i = iX_λ a_λ + S_i q̈_i + v_i × S_i q̇_i,
  // f_i = I_i a_i + v_i ×* I_i v_i, from v_0 = 0 and a_0 = −a_g.
  Motion<T> v{Vec3<T>::Zero(), Vec3<T>::Zero()};
  Motion<T> a{Vec3<T>::Zero(), -Cast<T>(gravity)};
  for (int i = 0; i < n; ++i) {
    const ChainJointTpl<S>& joint = chain.joints[static_cast<std::size_t>(i)];
    const Inertia<S> I = BodyInertiaOf(chain.bodies[static_cast<std::size_t>(i)]);
    a = spatial::MotionToChild(X[i], a);
    if (ddq) a = a + JointMotion(joint, (*ddq)(i));
    if (dq) {
      const Motion<T> vJ = JointMotion(joint, (*dq)(i));
      v = spatial::MotionToChild(X[i], v) + vJ;
      a = a + spatial::Cross(v, vJ);
      f[i] = spatial::Apply(I, a) + spatial::CrossForce(v, spatial::Apply(I, v));
    } else {
      f[i] = spatial::Apply(I, a);
    }
  }
  // Backward pass: τ_i = S_iᵀ f_i, f_λ += λX_i* f_i.
  JointVector<T, kMax> tau(n);
  for (int i = n - 1; i >= 0; --i) {
    tau(i) = JointForce(chain.joints[static_cast<std::size_t>(i)], f[i]);
    if (i > 0) f[i - 1] = f[i - 1] + spatial::ForceToParent(X[i], f[i]);
  }
  return tau;
}

// I^c S for a joint axis: revolute (Ī a, a × h), prismatic (h × a, m a).
template <typename S, typename T>
Force<T> InertiaTimesAxis(const Inertia<T>& Ic, const ChainJointTpl<S>& joint) {
  if (joint.type == JointType::kRevolute) return {spatial::Mul(Ic.I, joint.axis), -spatial::Cross(Ic.h, joint.axis)};
  return {spatial::Cross(Ic.h, joint.axis), Ic.m * joint.axis};
}

// RBDA Table 6.2 on given transforms.
template <typename S, typename T, int kMax>
JointMatrix<T, kMax> Crba(const ChainTpl<S>& chain, const BodyArray<Pose<T>, kMax>& X) {
  const int n = chain.dof();
  // Composite inertias: I^c_i = I_i, then I^c_λ += λX_i* I^c_i iX_λ from the tip down.
  BodyArray<Inertia<T>, kMax> Ic(n);
  for (int i = 0; i < n; ++i) Ic[i] = Cast<T>(BodyInertiaOf(chain.bodies[static_cast<std::size_t>(i)]));
  for (int i = n - 1; i > 0; --i) {
    const Inertia<T> moved = spatial::InertiaToParent(X[i], Ic[i]);
    Ic[i - 1].m += moved.m;
    Ic[i - 1].h += moved.h;
    Ic[i - 1].I += moved.I;
  }
  // H_ii = S_iᵀ F with F = I^c_i S_i; then F = λX_j* F down the chain, H_ij = H_ji = S_jᵀ F.
  JointMatrix<T, kMax> H(n, n);
  for (int i = 0; i < n; ++i) {
    Force<T> F = InertiaTimesAxis(Ic[i], chain.joints[static_cast<std::size_t>(i)]);
    H(i, i) = JointForce(chain.joints[static_cast<std::size_t>(i)], F);
    for (int j = i; j > 0; --j) {
      F = spatial::ForceToParent(X[j], F);
      H(i, j - 1) = JointForce(chain.joints[static_cast<std::size_t>(j - 1)], F);
      H(j - 1, i) = H(i, j - 1);
    }
  }
  return H;
}

// The dHdq recursion (rigid_body_dynamics.h) on given transforms.
template <typename S, typename T, int kMax>
JointVector<T, kMax> DHdqPasses(const ChainTpl<S>& chain, const BodyArray<Pose<T>, kMax>& X,
                                const JointVector<T, kMax>& dq, const Vec3<S>& gravity) {
  const int n = chain.dof();
  // Forward pass: velocities v_i (Table 5.1) and, for g, the base acceleration
  // −a_g in each body's frame; per body its momentum I_i v_i and the wrench
  // I_i (−a_g) that holds it against gravity.
  BodyArray<Motion<T>, kMax> v(n);
  BodyArray<Force<T>, kMax> hc(n), fc(n);
  Motion<T> v_parent{Vec3<T>::Zero(), Vec3<T>::Zero()};
  Motion<T> a_parent{Vec3<T>::Zero(), -Cast<T>(gravity)};
  for (int i = 0; i < n; ++i) {
    const Inertia<S> I = BodyInertiaOf(chain.bodies[static_cast<std::size_t>(i)]);
    v[i] = spatial::MotionToChild(X[i], v_parent) + JointMotion(chain.joints[static_cast<std::size_t>(i)], dq(i));
    a_parent = spatial::MotionToChild(X[i], a_parent);
    hc[i] = spatial::Apply(I, v[i]);
    fc[i] = spatial::Apply(I, a_parent);
    v_parent = v[i];
  }
  // Backward pass: accumulate h^c and the gravity wrenches beyond each joint;
  // (∂H/∂q)_k = −(v_k × S_k) · h^c_k + S_kᵀ f^c_k.
  JointVector<T, kMax> out(n);
  for (int k = n - 1; k >= 0; --k) {
    const ChainJointTpl<S>& joint = chain.joints[static_cast<std::size_t>(k)];
    const Motion<T> vxS = spatial::Cross(v[k], JointMotion(joint, T(1.0)));
    out(k) = -spatial::Dot(vxS, hc[k]) + JointForce(joint, fc[k]);
    if (k > 0) {
      hc[k - 1] = hc[k - 1] + spatial::ForceToParent(X[k], hc[k]);
      fc[k - 1] = fc[k - 1] + spatial::ForceToParent(X[k], fc[k]);
    }
  }
  return out;
}

}  // namespace rbd_internal

template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> InverseDynamics(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                                        const JointVector<T, kMaxDof>& dq, const JointVector<T, kMaxDof>& ddq,
                                        const typename ChainTpl<S>::Vector3& gravity) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size(), dq.size(), ddq.size()}, "InverseDynamics");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  return rbd_internal::Rnea(chain, X, &dq, &ddq, gravity);
}

template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> BiasForces(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                                   const JointVector<T, kMaxDof>& dq, const typename ChainTpl<S>::Vector3& gravity) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size(), dq.size()}, "BiasForces");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  return rbd_internal::Rnea<S, T, kMaxDof>(chain, X, &dq, nullptr, gravity);
}

template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> GravityTorques(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                                       const typename ChainTpl<S>::Vector3& gravity) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size()}, "GravityTorques");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  return rbd_internal::Rnea<S, T, kMaxDof>(chain, X, nullptr, nullptr, gravity);
}

template <typename S, typename T, int kMaxDof>
JointMatrix<T, kMaxDof> MassMatrix(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size()}, "MassMatrix");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  return rbd_internal::Crba(chain, X);
}

template <typename S, typename T, int kMaxDof>
void MassMatrixAndBiasForces(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                             const JointVector<T, kMaxDof>& dq, const typename ChainTpl<S>::Vector3& gravity,
                             JointMatrix<T, kMaxDof>* M, JointVector<T, kMaxDof>* bias) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size(), dq.size()}, "MassMatrixAndBiasForces");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  *M = rbd_internal::Crba(chain, X);
  *bias = rbd_internal::Rnea<S, T, kMaxDof>(chain, X, &dq, nullptr, gravity);
}

template <typename S, typename T, int kMaxDof>
JointVector<T, kMaxDof> dHdq(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q,
                             const JointVector<T, kMaxDof>& dq, const typename ChainTpl<S>::Vector3& gravity) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size(), dq.size()}, "dHdq");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  return rbd_internal::DHdqPasses<S, T, kMaxDof>(chain, X, dq, gravity);
}

template <typename S, typename T, int kMaxDof>
void RigidBodyTerms(const ChainTpl<S>& chain, const JointVector<T, kMaxDof>& q, const JointVector<T, kMaxDof>& dq,
                    const typename ChainTpl<S>::Vector3& gravity, JointMatrix<T, kMaxDof>* M,
                    JointVector<T, kMaxDof>* bias, JointVector<T, kMaxDof>* dH_dq) {
  rbd_internal::CheckScalars<S, T>();
  rbd_internal::CheckSizes<S, kMaxDof>(chain, {q.size(), dq.size()}, "RigidBodyTerms");
  rbd_internal::BodyArray<spatial::Pose<T>, kMaxDof> X(chain.dof());
  rbd_internal::JointPoses(chain, q, &X);
  if (M) *M = rbd_internal::Crba(chain, X);
  if (bias) *bias = rbd_internal::Rnea<S, T, kMaxDof>(chain, X, &dq, nullptr, gravity);
  if (dH_dq) *dH_dq = rbd_internal::DHdqPasses<S, T, kMaxDof>(chain, X, dq, gravity);
}

}  // namespace scaratune
