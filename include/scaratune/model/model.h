// Dynamics of the 2-DOF SCARA robot, paper Eq. (1):
//   tau = M(q) ddq + C(q, dq) dq        (q in rad, tau in N·m, M in kg·m²)
// plus the plant-only options for realistic studies (inertia scale, friction).
//
// Two readings of the printed coefficients (docs/explanation/model-and-laws.md):
//  - kPaper: M and C exactly as printed; dM/dt − 2C is not skew-symmetric.
//  - kConsistent: the same M, C from its Christoffel symbols, with
//    h = 0.003006 sin q2 + 0.002535 cos q2.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "scaratune/core/scalar.h"

namespace scaratune {

enum class ModelType { kPaper, kConsistent };

const char* ToString(ModelType type);
bool FromString(const std::string& name, ModelType* type);

struct UrdfRobot;  // model/urdf_robot.h: a robot from its URDF, with payload and gravity

// What the controller believes the robot is: one of the hand-coded models
// above, or a robot from its URDF (then `type` is unused). Implicit from a
// ModelType, so that a hand-coded model is written as before.
struct ControllerModel {
  ModelType type = ModelType::kPaper;
  std::shared_ptr<const UrdfRobot> robot;

  ControllerModel() = default;
  ControllerModel(ModelType model_type) : type(model_type) {}  // NOLINT(google-explicit-constructor)
  explicit ControllerModel(std::shared_ptr<const UrdfRobot> urdf_robot) : robot(std::move(urdf_robot)) {}
};

// The hand-coded model `type`, and no robot.
inline bool operator==(const ControllerModel& model, ModelType type) { return !model.robot && model.type == type; }
inline bool operator!=(const ControllerModel& model, ModelType type) { return !(model == type); }
// The same hand-coded model, or the same robot object.
inline bool operator==(const ControllerModel& a, const ControllerModel& b) {
  return a.robot ? a.robot == b.robot : !b.robot && a.type == b.type;
}

template <typename T>
Mat2<T> Inverse2(const Mat2<T>& m) {
  const T inv_det = 1.0 / (m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0));
  Mat2<T> inv;
  inv(0, 0) = m(1, 1) * inv_det;
  inv(0, 1) = -m(0, 1) * inv_det;
  inv(1, 0) = -m(1, 0) * inv_det;
  inv(1, 1) = m(0, 0) * inv_det;
  return inv;
}

template <typename T>
struct ModelTerms {
  Mat2<T> M;     // inertia, kg·m²
  Mat2<T> Minv;  // M⁻¹ (for the PCH law and the plant)
  Mat2<T> C;     // Coriolis/centripetal, so that C dq is the torque, N·m
  Vec2<T> dHdq;  // velocity-dependent term of paper Eq. (10), N·m (with g when has_gravity)
  // g(q), N·m, for a robot in a gravity field (planar_pair.h); the hand-coded
  // models have none, and the laws and the plant add it only when set.
  Vec2<T> g;
  bool has_gravity = false;
};

// paper Eq. (1); dHdq is the last term of Eq. (10) as docs/explanation/model-and-laws.md reads it.
// The same from s2 = sin q2 and c2 = cos q2 (so that one right-hand side
// evaluates them once for the controller's model and the plant's).
template <typename T>
ModelTerms<T> EvaluateModelAt(ModelType type, const T& s2, const T& c2, const Vec2<T>& dq) {
  ModelTerms<T> terms;
  terms.M(0, 0) = 0.006012 * c2 - 0.00507 * s2 + 0.065;
  terms.M(0, 1) = 0.003006 * c2 - 0.002535 * s2 + 0.02934;
  terms.M(1, 0) = terms.M(0, 1);
  terms.M(1, 1) = T(0.02934);
  terms.Minv = Inverse2<T>(terms.M);
  const T velocity_product = dq(0) * dq(0) + dq(0) * dq(1);
  terms.dHdq(0) = T(0.0);
  if (type == ModelType::kPaper) {
    terms.C(0, 0) = -0.01788 * s2 * dq(1);
    terms.C(0, 1) = -0.0008934 * s2 * dq(1);
    terms.C(1, 0) = 0.0008934 * s2 * dq(0);
    terms.C(1, 1) = T(0.0);
    terms.dHdq(1) = -0.0008934 * s2 * velocity_product;
  } else {
    const T h = 0.003006 * s2 + 0.002535 * c2;
    terms.C(0, 0) = -h * dq(1);
    terms.C(0, 1) = -h * (dq(0) + dq(1));
    terms.C(1, 0) = h * dq(0);
    terms.C(1, 1) = T(0.0);
    terms.dHdq(1) = h * velocity_product;
  }
  return terms;
}

template <typename T>
ModelTerms<T> EvaluateModel(ModelType type, const Vec2<T>& q, const Vec2<T>& dq) {
  using std::cos;
  using std::sin;
  return EvaluateModelAt<T>(type, sin(q(1)), cos(q(1)), dq);
}

// The hand-coded terms of a controller model (a robot's are chain_laws.h's
// ChainModelTerms, which the closed loop evaluates): throws
// std::invalid_argument for a robot.
template <typename T>
ModelTerms<T> EvaluateModel(const ControllerModel& model, const Vec2<T>& q, const Vec2<T>& dq) {
  if (model.robot) throw std::invalid_argument("EvaluateModel: a URDF robot has no hand-coded terms");
  return EvaluateModel<T>(model.type, q, dq);
}

// dM/dt along dq (for the skew-symmetry identity of the consistent model).
template <typename T>
Mat2<T> InertiaRate(const Vec2<T>& q, const Vec2<T>& dq) {
  using std::cos;
  using std::sin;
  const T dM11_dq2 = -0.006012 * sin(q(1)) - 0.00507 * cos(q(1));
  Mat2<T> dM;
  dM(0, 0) = dM11_dq2 * dq(1);
  dM(0, 1) = 0.5 * dM11_dq2 * dq(1);
  dM(1, 0) = dM(0, 1);
  dM(1, 1) = T(0.0);
  return dM;
}

// The physical robot being simulated (which may differ from the model the
// controller believes in).
struct PlantOptions {
  ModelType model = ModelType::kPaper;
  // A robot from its URDF instead of the hand-coded `model` (then unused):
  // M(q) q̈ = τ − C(q, q̇) q̇ − g(q) − friction, rigid_body_dynamics.h.
  std::shared_ptr<const UrdfRobot> robot;
  double inertia_scale = 1.0;                   // multiplies M and C
  std::array<double, 2> viscous_friction{0, 0};  // N·m·s/rad per joint
  std::array<double, 2> coulomb_friction{0, 0};  // N·m per joint
  double coulomb_velocity = 0.01;               // rad/s, tanh smoothing v_s

  // The one rule (Simulate checks it, the spec reader reports it); *field
  // "inertia_scale", "viscous_friction/1", ...; *error as ActuatorOptions::IsValid's.
  // A robot has 2 moving joints (*field "robot").
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// The joints' friction torques at dq: viscous plus tanh-smoothed Coulomb.
template <typename T>
Vec2<T> PlantFriction(const PlantOptions& plant, const Vec2<T>& dq) {
  using std::tanh;
  Vec2<T> friction;
  for (int j = 0; j < 2; ++j) {
    friction(j) = plant.viscous_friction[j] * dq(j);
    if (plant.coulomb_friction[j] != 0.0) {
      friction(j) += plant.coulomb_friction[j] * tanh(dq(j) / plant.coulomb_velocity);
    }
  }
  return friction;
}

// Plant acceleration: M ddq = tau + tau_disturbance − C dq − g − friction(dq)
// (g only when terms.has_gravity).
// `terms` = EvaluateModel(plant.model, q, dq). The torque's scalar U may differ
// from the state's T (double state, Jet torque: the acceleration's derivatives
// with respect to what the torque depends on, at a fixed state).
template <typename T, typename U>
Vec2<Promoted<T, U>> PlantAcceleration(const PlantOptions& plant, const ModelTerms<T>& terms, const Vec2<T>& dq,
                                       const Vec2<U>& tau_total) {
  const Vec2<T> friction = PlantFriction(plant, dq);
  if (terms.has_gravity) {
    const Vec2<T> bias = terms.C * dq + terms.g;
    const Vec2<Promoted<T, U>> rhs = tau_total - plant.inertia_scale * bias - friction;
    return terms.Minv * rhs / plant.inertia_scale;
  }
  if (plant.inertia_scale == 1.0) return terms.Minv * (tau_total - terms.C * dq - friction);
  const Vec2<Promoted<T, U>> rhs = tau_total - plant.inertia_scale * (terms.C * dq) - friction;
  return terms.Minv * rhs / plant.inertia_scale;
}

// The same for a robot plant (plant.robot): M ddq = tau_total − bias − friction(dq)
// with M = M(q) and bias = C(q, dq) dq + g(q) of the robot, both scaled by
// plant.inertia_scale (every inertial parameter scaled alike).
template <typename T, typename U>
Vec2<Promoted<T, U>> PlantAcceleration(const PlantOptions& plant, const Mat2<T>& M, const Vec2<T>& bias,
                                       const Vec2<T>& dq, const Vec2<U>& tau_total) {
  const Vec2<T> friction = PlantFriction(plant, dq);
  const Vec2<Promoted<T, U>> rhs = tau_total - plant.inertia_scale * bias - friction;
  return Inverse2<T>(M) * rhs / plant.inertia_scale;
}

template <typename T>
Vec2<T> PlantAcceleration(const PlantOptions& plant, const Vec2<T>& q, const Vec2<T>& dq,
                          const Vec2<T>& tau_total) {
  return PlantAcceleration<T>(plant, EvaluateModel(plant.model, q, dq), dq, tau_total);
}

}  // namespace scaratune
