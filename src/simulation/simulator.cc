#include "scaratune/simulation/simulator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/options_check.h"

namespace scaratune {

std::vector<double> Breakpoints(const ScenarioOptions& scenario, const ControllerParams<double>& controller,
                                double duration) {
  std::vector<double> times{0.0, duration};
  const auto add = [&](double t) {
    if (t > 0.0 && t < duration) times.push_back(t);
  };
  if (controller.type == ControllerType::kHybrid) add(controller.t1);
  for (const Disturbance& d : scenario.disturbances) {
    add(d.start);
    if (d.end) add(*d.end);
  }
  if (scenario.actuator.sample_time) {
    const double ts = *scenario.actuator.sample_time;
    const long n = static_cast<long>(std::floor(duration / ts));
    for (long k = 1; k <= n; ++k) add(k * ts);
  }
  std::sort(times.begin(), times.end());
  std::vector<double> unique;
  for (double t : times) {
    if (unique.empty() || t - unique.back() > 1e-12 * std::max(1.0, t)) unique.push_back(t);
  }
  unique.back() = duration;
  return unique;
}

bool Disturbance::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (joint != 0 && joint != 1) return check.ExpectedInteger("joint", 1, 2, static_cast<long long>(joint) + 1);
  if (!(start >= 0.0) || !std::isfinite(start)) return check.Expected("start", "a non-negative number", start);
  if (end && (!(*end > start) || !std::isfinite(*end))) {
    return check.Expected("end", "an end time after start " + ShownNumber(start), *end);
  }
  if (!std::isfinite(torque)) return check.Expected("torque", "a finite number", torque);
  return true;
}

bool ScenarioOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!check.Nested("reference", reference)) return false;
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(initial_state[i])) {
      return check.Expected("initial_state/" + std::to_string(i), "a finite number", initial_state[i]);
    }
  }
  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    if (!check.Nested("disturbances/" + std::to_string(i), disturbances[i])) return false;
  }
  if (!check.Nested("", actuator)) return false;
  if (sensor) {
    if (!check.Nested("sensor", *sensor)) return false;
    if (!actuator.sample_time) {
      return check.Fail("sensor", "a sensor belongs to a sampled controller: the scenario needs a \"sample_time\"");
    }
  }
  return check.Nested("plant", plant);
}

bool SimulationOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!(duration > 0.0) || !std::isfinite(duration)) return check.Expected("duration", "a positive number", duration);
  if (!(output_step > 0.0) || !std::isfinite(output_step)) {
    return check.Expected("output_step", "a positive number", output_step);
  }
  if (output_step > duration) {
    return check.Fail("output_step",
                      "output_step " + ShownNumber(output_step) + " exceeds the duration " + ShownNumber(duration));
  }
  std::string rule, member;
  if (integrator.IsValid(&rule, &member)) return true;
  // The study file's name of the rk4 step.
  return check.Fail(member == "rk4_step" ? "step" : member, OptionsRule(rule, member));
}

void CheckSimulationOptions(const ScenarioOptions& scenario, const SimulationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("Simulate: simulation options: " + error);
  if (!scenario.IsValid(&error)) throw std::invalid_argument("Simulate: scenario options: " + error);
}

// ---- ClosedLoop's robot path (declared in simulator.h) ----

template <typename T>
template <typename X>
JointVector<X> ClosedLoop<T>::Joints(const Vec2<X>& v) {
  JointVector<X> out(2);
  out(0) = v(0);
  out(1) = v(1);
  return out;
}

template <typename T>
template <typename X>
ChainModelTerms<X> ClosedLoop<T>::RobotTerms(const UrdfRobot& robot, const Vec2<X>& q, const Vec2<X>& dq,
                                             ControllerType type) {
  return EvaluateChainModel(robot.chain, Joints(q), Joints(dq), robot.gravity, type);
}

template <typename T>
template <typename X, typename G, typename B>
Vec2<Promoted<X, G>> ClosedLoop<T>::RobotControllerTorque(const ChainModelTerms<X>& terms,
                                                          const ChainControllerParams<G>& gains, double t,
                                                          const B& t1, const Vec2<X>& q, const Vec2<X>& dq,
                                                          const ReferenceSample& ref) {
  ChainControllerInput<X> in;
  in.q = Joints(q);
  in.dq = Joints(dq);
  in.ref = ToChainReference(ref);
  const JointVector<Promoted<X, G>> tau = ChainControllerTorque<X, G, B>(terms, gains, t, t1, in);
  return Vec2<Promoted<X, G>>(tau(0), tau(1));
}

template <typename T>
Vec2<T> ClosedLoop<T>::RobotSaturatedControl(double t, const Vec4<T>& x, const T& t1) const {
  const Vec2<T> q = x.template head<2>();
  const Vec2<T> dq = x.template tail<2>();
  const ReferenceSample ref = EvaluateReference(scenario_.reference, t);
  return Saturate(scenario_.actuator,
                  RobotControllerTorque<T, T, T>(RobotTerms(*controller_model_.robot, q, dq, controller_.type),
                                                 chain_controller_, t, t1, q, dq, ref));
}

template <typename T>
Vec2<T> ClosedLoop<T>::RobotTorqueByChainRule(double t, const Vec4<T>& x, const Vec4<double>& xv,
                                              const Vec4<Jet4>& xj, const ReferenceSample& ref,
                                              const DiscreteState<T>& mode) const {
  const UrdfRobot& robot = *controller_model_.robot;
  const Vec2<double> q = xv.template head<2>(), dq = xv.template tail<2>();
  Vec2<T> tau = RobotControllerTorque<double, T, T>(RobotTerms(robot, q, dq, controller_.type), chain_controller_, t,
                                                    mode.t1, q, dq, ref);
  const Vec2<Jet4> q_x = xj.template head<2>(), dq_x = xj.template tail<2>();
  const Vec2<Jet4> tau_x = RobotControllerTorque<Jet4, double, double>(
      RobotTerms(robot, q_x, dq_x, controller_.type), chain_values_, t, Value(mode.t1), q_x, dq_x, ref);
  if constexpr (!std::is_same_v<T, double>) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 4; ++i) tau(j).v += tau_x(j).v(i) * x(i).v;
    }
  }
  return Saturate(scenario_.actuator, tau);
}

template <typename T>
template <typename X, typename G>
void ClosedLoop<T>::RobotRhs(const ControllerParams<G>& gains, const ChainControllerParams<G>& chain_gains,
                             const Vec2<G>& held, const G& t1, double t, const Vec4<X>& x,
                             Vec4<Promoted<X, G>>* dx) const {
  using R = Promoted<X, G>;
  const Vec2<X> q = x.template head<2>();
  const Vec2<X> dq = x.template tail<2>();
  const UrdfRobot* plant_robot = scenario_.plant.robot.get();
  const UrdfRobot* controller_robot = controller_model_.robot.get();
  const bool shared = plant_robot != nullptr && plant_robot == controller_robot;
  // The controller's terms, with M and the bias if shared; initialised in
  // place (a ChainModelTerms is ~900 bytes of fixed storage: no copy per call).
  const bool evaluated = controller_robot != nullptr && !mode_->holding;
  const ChainModelTerms<X> terms =
      evaluated ? RobotTerms(*controller_robot, q, dq, shared ? ControllerType::kHybrid : gains.type)
                : ChainModelTerms<X>();
  Vec2<R> tau;
  if (mode_->holding) {
    tau = held.template cast<R>();
  } else {
    const ReferenceSample ref = EvaluateReference(scenario_.reference, t);
    if (controller_robot) {
      tau = Saturate(scenario_.actuator, RobotControllerTorque<X, G, G>(terms, chain_gains, t, t1, q, dq, ref));
    } else {
      ControllerInput<X> in;
      in.q = q;
      in.dq = dq;
      in.ref = ref;
      tau = Saturate(scenario_.actuator,
                     ControllerTorque<X>(EvaluateModel<X>(controller_model_.type, q, dq), gains, t, t1, in));
    }
  }
  tau += mode_->disturbance.template cast<R>();
  dx->template head<2>() = dq.template cast<R>();
  if (!plant_robot) {
    dx->template tail<2>() =
        PlantAcceleration<X>(scenario_.plant, EvaluateModel<X>(scenario_.plant.model, q, dq), dq, tau);
    return;
  }
  Mat2<X> M;
  Vec2<X> bias;
  if (shared && evaluated) {
    M << terms.M(0, 0), terms.M(0, 1), terms.M(1, 0), terms.M(1, 1);
    bias << terms.bias(0), terms.bias(1);
  } else {
    JointMatrix<X> M_q;
    JointVector<X> bias_q;
    MassMatrixAndBiasForces(plant_robot->chain, Joints(q), Joints(dq), plant_robot->gravity, &M_q, &bias_q);
    M << M_q(0, 0), M_q(0, 1), M_q(1, 0), M_q(1, 1);
    bias << bias_q(0), bias_q(1);
  }
  dx->template tail<2>() = PlantAcceleration<X>(scenario_.plant, M, bias, dq, tau);
}

// The scalars in use: T = double, and the Jet widths of the gradients and
// tests (a missing one is a link error naming ClosedLoop<ceres::Jet<double, N>>).
namespace simulator_robot {
template <int N>
using Jet = ceres::Jet<double, N>;
}  // namespace simulator_robot
#define SCARATUNE_ROBOT_RHS(T, X, G)                                                                          \
  template void ClosedLoop<T>::RobotRhs<X, G>(const ControllerParams<G>&, const ChainControllerParams<G>&, \
                                              const Vec2<G>&, const G&, double, const Vec4<X>&,              \
                                              Vec4<Promoted<X, G>>*) const;
#define SCARATUNE_ROBOT_MEMBERS(T)                                                                            \
  template Vec2<T> ClosedLoop<T>::RobotSaturatedControl(double, const Vec4<T>&, const T&) const;            \
  template Vec2<T> ClosedLoop<T>::RobotTorqueByChainRule(double, const Vec4<T>&, const Vec4<double>&,       \
                                                         const Vec4<simulator_robot::Jet<4>>&,              \
                                                         const ReferenceSample&, const DiscreteState<T>&) const; \
  SCARATUNE_ROBOT_RHS(T, double, double)                                                                      \
  SCARATUNE_ROBOT_RHS(T, simulator_robot::Jet<4>, simulator_robot::Jet<4>)
// (Jet<4>, Jet<4>) is among the members' already (ValueJacobian's scalar).
#define SCARATUNE_ROBOT_INSTANTIATE_JET4()                                      \
  SCARATUNE_ROBOT_MEMBERS(simulator_robot::Jet<4>)                              \
  SCARATUNE_ROBOT_RHS(simulator_robot::Jet<4>, double, simulator_robot::Jet<4>)
#define SCARATUNE_ROBOT_INSTANTIATE_JET(N)                                                       \
  SCARATUNE_ROBOT_MEMBERS(simulator_robot::Jet<N>)                                               \
  SCARATUNE_ROBOT_RHS(simulator_robot::Jet<N>, simulator_robot::Jet<N>, simulator_robot::Jet<N>) \
  SCARATUNE_ROBOT_RHS(simulator_robot::Jet<N>, double, simulator_robot::Jet<N>)

SCARATUNE_ROBOT_MEMBERS(double)
SCARATUNE_ROBOT_INSTANTIATE_JET(3)
SCARATUNE_ROBOT_INSTANTIATE_JET4()
SCARATUNE_ROBOT_INSTANTIATE_JET(12)
#undef SCARATUNE_ROBOT_INSTANTIATE_JET4
#undef SCARATUNE_ROBOT_INSTANTIATE_JET
#undef SCARATUNE_ROBOT_MEMBERS
#undef SCARATUNE_ROBOT_RHS

}  // namespace scaratune
