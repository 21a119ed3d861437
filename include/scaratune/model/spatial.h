// Spatial (6D) vector arithmetic written with 3D quantities, for the
// algorithms of rigid_body_dynamics.h. Featherstone, "Rigid Body Dynamics
// Algorithms" (2008), Ch. 2 and Appendix A (efficient spatial arithmetic):
//  - a motion vector m = (ω, v_O): angular velocity and the linear velocity of
//    the body point at the frame origin O; a force vector f = (n_O, f).
//  - a coordinate change between a parent frame λ and a child frame i whose
//    axes are R (columns: i's axes in λ's coordinates) and origin p (in λ):
//      iX_λ m  = (Rᵀ ω, Rᵀ (v + ω × p))            (motion, λ → i)
//      λX_i* f = (R n + p × R f, R f)               (force, i → λ)
//    i.e. Featherstone's E = Rᵀ and r = p.
//  - cross products: m1 × m2 = (ω1 × ω2, ω1 × v2 + v1 × ω2),
//    m ×* f = (ω × n + v × f, ω × f).
//  - a spatial inertia about O as (m, h = m c, Ī_O = Ī_c − m [c]×²), the 3D
//    blocks of Featherstone's rigid-body inertia: I m = (Ī_O ω + h × v, m v − h × ω).
// Everything is templated on the scalar; a helper mixing a chain scalar S
// (double) with a state scalar T (double or ceres::Jet) returns T.
//
// The 3×3 products, dot and cross products are written out in a fixed order
// instead of Eigen's (which vectorises double and sums in another order than
// it does Jets): so the value part of a Jet result is the double result bit
// for bit, as the integrator's Jet runs expect of a right-hand side.
#pragma once

#include <utility>

#include <Eigen/Core>

// The helpers are forced inline: each is a few flops on 3-vectors, called
// several times per body in every pass of rigid_body_dynamics.h, and GCC keeps
// them out of line otherwise (a third of a 2-joint right-hand side's time).
#if defined(__GNUC__)
#define SCARATUNE_SPATIAL_INLINE inline __attribute__((always_inline))
#else
#define SCARATUNE_SPATIAL_INLINE inline
#endif

namespace scaratune {
namespace spatial {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// The scalar of a product of an A and a B (double × Jet is a Jet).
template <typename A, typename B>
using Product = decltype(std::declval<A>() * std::declval<B>());

template <typename T>
struct Motion {
  Vec3<T> w;  // ω, rad/s (or rad/s² for an acceleration)
  Vec3<T> v;  // v_O, m/s (or m/s²)
};

template <typename T>
struct Force {
  Vec3<T> n;  // moment about O, N·m (or angular momentum, kg·m²/s)
  Vec3<T> f;  // force, N (or linear momentum, kg·m/s)
};

// A rigid body's (or a composite's) inertia about the frame origin.
template <typename T>
struct Inertia {
  T m;         // kg
  Vec3<T> h;   // first moment m c, kg·m
  Mat3<T> I;   // Ī_O, kg·m², about O
};

// A child frame's pose in its parent: axes R, origin p (see the top).
template <typename T>
struct Pose {
  Mat3<T> R;
  Vec3<T> p;
};

// ---- 3D kernels in a fixed order ----

// A b.
template <typename A, typename B>
SCARATUNE_SPATIAL_INLINE Vec3<Product<A, B>> Mul(const Mat3<A>& M, const Vec3<B>& b) {
  Vec3<Product<A, B>> out;
  for (int r = 0; r < 3; ++r) out(r) = M(r, 0) * b(0) + M(r, 1) * b(1) + M(r, 2) * b(2);
  return out;
}

// Aᵀ b.
template <typename A, typename B>
SCARATUNE_SPATIAL_INLINE Vec3<Product<A, B>> MulTransposed(const Mat3<A>& M, const Vec3<B>& b) {
  Vec3<Product<A, B>> out;
  for (int r = 0; r < 3; ++r) out(r) = M(0, r) * b(0) + M(1, r) * b(1) + M(2, r) * b(2);
  return out;
}

// A B.
template <typename A, typename B>
SCARATUNE_SPATIAL_INLINE Mat3<Product<A, B>> Mul(const Mat3<A>& L, const Mat3<B>& M) {
  Mat3<Product<A, B>> out;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) out(r, c) = L(r, 0) * M(0, c) + L(r, 1) * M(1, c) + L(r, 2) * M(2, c);
  }
  return out;
}

template <typename A, typename B>
SCARATUNE_SPATIAL_INLINE Product<A, B> Dot(const Vec3<A>& a, const Vec3<B>& b) {
  return a(0) * b(0) + a(1) * b(1) + a(2) * b(2);
}

template <typename A, typename B>
SCARATUNE_SPATIAL_INLINE Vec3<Product<A, B>> Cross(const Vec3<A>& a, const Vec3<B>& b) {
  Vec3<Product<A, B>> out;
  out(0) = a(1) * b(2) - a(2) * b(1);
  out(1) = a(2) * b(0) - a(0) * b(2);
  out(2) = a(0) * b(1) - a(1) * b(0);
  return out;
}

// [a]×: the cross-product matrix, [a]× b = a × b.
template <typename T>
SCARATUNE_SPATIAL_INLINE Mat3<T> Skew(const Vec3<T>& a) {
  Mat3<T> s;
  s << T(0.0), -a(2), a(1), a(2), T(0.0), -a(0), -a(1), a(0), T(0.0);
  return s;
}

// ---- spatial operations ----

// iX_λ m.
template <typename T>
SCARATUNE_SPATIAL_INLINE Motion<T> MotionToChild(const Pose<T>& X, const Motion<T>& m) {
  return {MulTransposed(X.R, m.w), MulTransposed(X.R, Vec3<T>(m.v + Cross(m.w, X.p)))};
}

// λX_i* f.
template <typename T>
SCARATUNE_SPATIAL_INLINE Force<T> ForceToParent(const Pose<T>& X, const Force<T>& f) {
  const Vec3<T> Rf = Mul(X.R, f.f);
  return {Mul(X.R, f.n) + Cross(X.p, Rf), Rf};
}

// m1 × m2 (motion cross product).
template <typename T>
SCARATUNE_SPATIAL_INLINE Motion<T> Cross(const Motion<T>& m1, const Motion<T>& m2) {
  return {Cross(m1.w, m2.w), Cross(m1.w, m2.v) + Cross(m1.v, m2.w)};
}

// m ×* f (force cross product).
template <typename T>
SCARATUNE_SPATIAL_INLINE Force<T> CrossForce(const Motion<T>& m, const Force<T>& f) {
  return {Cross(m.w, f.n) + Cross(m.v, f.f), Cross(m.w, f.f)};
}

// m · f (power, or a joint torque when m is a joint axis).
template <typename T>
SCARATUNE_SPATIAL_INLINE T Dot(const Motion<T>& m, const Force<T>& f) {
  return Dot(m.w, f.n) + Dot(m.v, f.f);
}

// I m for an inertia in the chain scalar S and a motion in T.
template <typename S, typename T>
SCARATUNE_SPATIAL_INLINE Force<T> Apply(const Inertia<S>& I, const Motion<T>& m) {
  Force<T> out;
  out.n = Mul(I.I, m.w) + Cross(I.h, m.v);
  out.f = I.m * m.v - Cross(I.h, m.w);
  return out;
}

template <typename T>
SCARATUNE_SPATIAL_INLINE Motion<T> operator+(const Motion<T>& a, const Motion<T>& b) {
  return {a.w + b.w, a.v + b.v};
}

template <typename T>
SCARATUNE_SPATIAL_INLINE Force<T> operator+(const Force<T>& a, const Force<T>& b) {
  return {a.n + b.n, a.f + b.f};
}

// The inertia of a body from its mass, centre of mass c and Ī_c (about c):
// h = m c, Ī_O = Ī_c + m (|c|² 1 − c cᵀ)  (parallel axes).
template <typename S>
SCARATUNE_SPATIAL_INLINE Inertia<S> BodySpatialInertia(const S& mass, const Vec3<S>& c, const Mat3<S>& inertia_c) {
  Inertia<S> out;
  out.m = mass;
  out.h = mass * c;
  out.I = inertia_c - mass * (c * c.transpose());
  out.I.diagonal().array() += mass * Dot(c, c);
  return out;
}

// λX_i* I iX_λ: a child's inertia (about its origin, its axes) about the
// parent's origin in the parent's axes. With u = R h:
// Ī' = R Ī Rᵀ + 2 (u·p) 1 − u pᵀ − p uᵀ + m (|p|² 1 − p pᵀ), h' = u + m p.
template <typename T>
SCARATUNE_SPATIAL_INLINE Inertia<T> InertiaToParent(const Pose<T>& X, const Inertia<T>& I) {
  Inertia<T> out;
  out.m = I.m;
  const Vec3<T> u = Mul(X.R, I.h);
  out.h = u + I.m * X.p;
  const Mat3<T> upT = u * X.p.transpose();
  const Mat3<T> RI = Mul(X.R, I.I);
  out.I = Mul(RI, Mat3<T>(X.R.transpose())) - upT - upT.transpose() - I.m * (X.p * X.p.transpose());
  const T diagonal = T(2.0) * Dot(u, X.p) + I.m * Dot(X.p, X.p);
  out.I.diagonal().array() += diagonal;
  return out;
}

}  // namespace spatial
}  // namespace scaratune
