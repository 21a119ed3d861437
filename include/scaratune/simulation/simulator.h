// Closed loop = plant + controller + actuator + scenario, integrated from
// breakpoint to breakpoint (blend start t1, disturbance edges, sample
// instants, the horizon) so that no step straddles a known discontinuity.
// The optional β re-trigger of the hybrid law (docs/explanation/model-and-laws.md, Eq. (25)) is a
// state event located on the dense output.
//
// The plant and the controller's model are each a hand-coded model (model.h)
// or a 2-joint robot from its URDF (urdf_robot.h). A robot with a planar
// pair (two parallel revolute axes, planar_pair.h) gives its closed-form M,
// C and g to the hand-coded right-hand side and laws; any other robot's M(q)
// and C(q, q̇) q̇ + g(q) drive the plant by the recursive algorithms and the
// controller runs the chain laws (chain_laws.h); both compensate the
// controller model's gravity. With neither a robot, the right-hand side is
// the hand-coded one, bit for bit.
#pragma once

#include <array>
#include <chrono>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "scaratune/model/actuator.h"
#include "scaratune/model/chain_laws.h"
#include "scaratune/model/controllers.h"
#include "scaratune/model/model.h"
#include "scaratune/model/reference.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/sensor.h"
#include "scaratune/model/urdf_robot.h"
#include "scaratune/simulation/integrator.h"

namespace scaratune {

// A step torque on one joint from `start` to `end` (or to the end of the run).
struct Disturbance {
  int joint = 0;  // 0-based
  double start = 0.0;
  std::optional<double> end;
  double torque = 0.0;  // N·m

  // joint 0 or 1, start ≥ 0, end after start, finite torque; *field "joint",
  // "start", "end", "torque" (*error as ActuatorOptions::IsValid's; the joint
  // shown 1-based, as study files give it).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct ScenarioOptions {
  std::string name = "step";
  ReferenceOptions reference;
  std::array<double, 4> initial_state{0, 0, 0, 0};  // q1, q2, dq1, dq2
  std::vector<Disturbance> disturbances;
  ActuatorOptions actuator;
  std::optional<SensorOptions> sensor;  // needs actuator.sample_time
  PlantOptions plant;  // with the scenario's overrides applied

  // Every rule of the scenario's options, as its block of a study file names
  // them: "reference/omega", "initial_state/2", "disturbances/1/end",
  // "torque_limit/0" and "sample_time" (the actuator's fields sit in the
  // scenario's own block), "sensor/delay", "sensor" (a sensor needs a
  // sample_time), "plant/inertia_scale". The name's rules are the study's
  // (Study::IsValid): names become parts of output file names.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct SimulationOptions {
  double duration = 2.0;      // s
  double output_step = 1e-4;  // s, CSV grid only; metrics use the dense solution
  IntegratorOptions integrator;

  // duration and output_step positive, output_step ≤ duration, and the
  // integrator's rules; *field "duration", "output_step" or the integrator's
  // (its fields sit in the simulation block; rk4_step is the file's "step").
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// State of the hybrid system that is constant between events.
template <typename T>
struct DiscreteState {
  T t1 = T(0.0);               // blend start in force; a Jet's parts are dt1/dp (β re-trigger)
  bool holding = false;        // zero-order hold active
  Vec2<T> held_tau = Vec2<T>::Zero();
  Eigen::Vector2d disturbance = Eigen::Vector2d::Zero();  // N·m
};

template <typename T>
struct SimulationResult {
  SolverStatus status = SolverStatus::kOk;
  double t_stop = 0.0;  // where the run ended (the horizon if ok)
  std::string message;
  SolverStats stats;
  DenseSolution<T, 4> solution;
  std::vector<DiscreteState<T>> modes;  // indexed by Segment::mode
  std::vector<double> blend_starts;     // t1 and every β re-trigger
  double wall_time_s = 0.0;
};

template <typename T>
ControllerParams<double> ControllerValues(const ControllerParams<T>& c) {
  ControllerParams<double> v;
  v.type = c.type;
  for (int j = 0; j < 2; ++j) {
    v.backstepping.k1(j) = Value(c.backstepping.k1(j));
    v.backstepping.k2(j) = Value(c.backstepping.k2(j));
    v.pch.KP(j) = Value(c.pch.KP(j));
    v.pch.KD(j) = Value(c.pch.KD(j));
  }
  for (int i = 0; i < 3; ++i) v.pch.a(i) = Value(c.pch.a(i));
  v.T_C = Value(c.T_C);
  v.t1 = c.t1;
  v.beta = c.beta;
  return v;
}

template <typename T>
class ClosedLoop {
 public:
  using Jet4 = ceres::Jet<double, 4>;
  // x = (q, dq) and Rhs sets d(q)/dt = dq in every mode (integrator.h, PositionStates).
  static constexpr int kPositionStates = 2;

  ClosedLoop(const ControllerModel& controller_model, const ControllerParams<T>& controller,
             const ScenarioOptions& scenario)
      : controller_model_(controller_model),
        controller_(controller),
        values_(ControllerValues(controller)),
        jet_gains_(CastGains<Jet4>(values_)),
        scenario_(scenario),
        plant_source_(SourceOf(scenario_.plant.model, scenario_.plant.robot.get())),
        controller_source_(SourceOf(controller_model_.type, controller_model_.robot.get())),
        same_source_(plant_source_.pair ? plant_source_.pair == controller_source_.pair
                                        : !controller_source_.pair && plant_source_.type == controller_source_.type),
        robot_((scenario_.plant.robot && !plant_source_.pair) || (controller_model_.robot && !controller_source_.pair)) {
    if (robot_) {
      chain_controller_ = ToChainParams(controller_);
      chain_values_ = ToChainParams(values_);
      chain_jet_gains_ = ToChainParams(jet_gains_);
    }
  }

  void SetMode(const DiscreteState<T>* mode) { mode_ = mode; }

  // Controller output after saturation (before the hold).
  Vec2<T> SaturatedControl(double t, const Vec4<T>& x, const T& t1) const {
    ControllerInput<T> in;
    in.q = x.template head<2>();
    in.dq = x.template tail<2>();
    in.ref = EvaluateReference(scenario_.reference, t);
    if (controller_model_.robot && !controller_source_.pair) return RobotSaturatedControl(t, x, t1);
    using std::cos;
    using std::sin;
    const T q2 = in.q(1);
    return Saturate(scenario_.actuator,
                    ControllerTorque<T>(TermsAt<T>(controller_source_, sin(q2), cos(q2), in.q, in.dq), controller_, t,
                                        t1, in));
  }

  // The torque the actuator applies (after saturation and hold, without disturbances).
  Vec2<T> AppliedTorque(double t, const Vec4<T>& x, const DiscreteState<T>& mode) const {
    if (mode.holding) return mode.held_tau;
    return SaturatedControl(t, x, mode.t1);
  }

  // AppliedTorque with the derivative parts by the chain rule, for a Jet T:
  // τ_p with the gains' Jets at the state's values, plus τ_x·x' with τ_x by
  // Jet4 at those values (cheaper than carrying x's Jets through the model);
  // the same value bits as AppliedTorque. For T = double, AppliedTorque.
  Vec2<T> AppliedTorqueByChainRule(double t, const Vec4<T>& x, const DiscreteState<T>& mode) const {
    if constexpr (std::is_same_v<T, double>) {
      return AppliedTorque(t, x, mode);
    } else {
      if (mode.holding) return mode.held_tau;
      Vec4<double> xv;
      Vec4<Jet4> xj;
      for (int i = 0; i < 4; ++i) {
        xv(i) = Value(x(i));
        xj(i) = Jet4(xv(i), i);
      }
      const ReferenceSample ref = EvaluateReference(scenario_.reference, t);
      if (controller_model_.robot && !controller_source_.pair) return RobotTorqueByChainRule(t, x, xv, xj, ref, mode);
      // sin q2 and cos q2 once; their Jet4 parts as sin and cos of a Jet would give them.
      const double s2 = std::sin(xv(1)), c2 = std::cos(xv(1));
      Jet4 s2_x(s2), c2_x(c2);
      s2_x.v(1) = c2;
      c2_x.v(1) = -s2;
      ControllerInput<double> in{xv.template head<2>(), xv.template tail<2>(), ref};
      Vec2<T> tau = ControllerTorque<double, T, T>(TermsAt<double>(controller_source_, s2, c2, in.q, in.dq),
                                                   controller_, t, mode.t1, in);
      ControllerInput<Jet4> in_x{xj.template head<2>(), xj.template tail<2>(), ref};
      const Vec2<Jet4> tau_x = ControllerTorque<Jet4, double, double>(
          TermsAt<Jet4>(controller_source_, s2_x, c2_x, in_x.q, in_x.dq), values_, t, Value(mode.t1), in_x);
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 4; ++i) tau(j).v += tau_x(j).v(i) * x(i).v;
      }
      return Saturate(scenario_.actuator, tau);
    }
  }

  // dx/dt in the mode set by SetMode.
  void Derivative(double t, const Vec4<T>& x, Vec4<T>* dx) const {
    Rhs<T>(controller_, chain_controller_, mode_->held_tau, mode_->t1, t, x, dx);
  }

  // dx/dt with the state held at values x: its derivative parts are ∂f/∂p, the
  // derivatives through the gains, the held torque and the blend start only (for
  // a Jet T; the integrator's forward sensitivities). The state's own terms
  // (sin q2, the model, friction) are evaluated in double.
  void ParameterDerivative(double t, const Vec4<double>& x, Vec4<T>* dx) const {
    Rhs<double>(controller_, chain_controller_, mode_->held_tau, mode_->t1, t, x, dx);
  }

  // The same on values only (gains and held torque without derivative parts):
  // for T = double exactly Derivative; the integrator solves its stage
  // equations with it and carries derivative parts separately.
  void ValueDerivative(double t, const Vec4<double>& x, Vec4<double>* dx) const {
    Rhs<double>(values_, chain_values_, HeldValues<double>(), Value(mode_->t1), t, x, dx);
  }

  // ∂(dx/dt)/∂x on values, by forward-mode differentiation (ceres::Jet<double, 4>).
  void ValueJacobian(double t, const Vec4<double>& x, Eigen::Matrix4d* jac) const {
    Vec4<Jet4> xj, dj;
    for (int i = 0; i < 4; ++i) xj(i) = Jet4(x(i), i);
    Rhs<Jet4>(jet_gains_, chain_jet_gains_, HeldValues<Jet4>(), Jet4(Value(mode_->t1)), t, xj, &dj);
    for (int i = 0; i < 4; ++i) jac->row(i) = dj(i).v.transpose();
  }

  // max_j |q_j − qd_j| − β: rises through zero when the β re-trigger fires.
  double BetaEvent(double t, const Vec4<T>& x) const {
    const ReferenceSample ref = EvaluateReference(scenario_.reference, t);
    const double e = std::max(std::abs(Value(x(0)) - ref.qd(0)), std::abs(Value(x(1)) - ref.qd(1)));
    return e - *controller_.beta;
  }

  // The time of a β re-trigger found at t on the dense output, as the blend
  // start that follows it: the value t, and for a Jet the derivative parts
  // dt_e/dp = −(∂g/∂x · ∂x/∂p)/ġ of the implicit-function rule on BetaEvent's
  // g = |q_j − qd_j| − β (j the joint at the maximum), ġ = sign(e_j)(dq_j − dqd_j).
  T BetaEventTime(double t, const Vec4<T>& x) const {
    if constexpr (std::is_same_v<T, double>) return t;
    const ReferenceSample ref = EvaluateReference(scenario_.reference, t);
    const int j = std::abs(Value(x(0)) - ref.qd(0)) >= std::abs(Value(x(1)) - ref.qd(1)) ? 0 : 1;
    const T e = x(j) - T(ref.qd(j));
    const double e_rate = Value(x(2 + j)) - ref.dqd(j);
    return T(t) - (e - T(Value(e))) / e_rate;
  }

  const ControllerModel& controller_model() const { return controller_model_; }
  const ControllerParams<T>& controller() const { return controller_; }
  const ScenarioOptions& scenario() const { return scenario_; }

 private:
  template <typename S>
  Vec2<S> HeldValues() const {
    Vec2<S> held;
    for (int j = 0; j < 2; ++j) held(j) = S(Value(mode_->held_tau(j)));
    return held;
  }

  // The right-hand side for a state of scalar X and gains (and held torque and
  // blend start) of scalar G; dx has the promoted scalar (G when X is double).
  template <typename X, typename G>
  void Rhs(const ControllerParams<G>& gains, const ChainControllerParams<G>& chain_gains, const Vec2<G>& held,
           const G& t1, double t, const Vec4<X>& x, Vec4<Promoted<X, G>>* dx) const {
    using std::cos;
    using std::sin;
    using R = Promoted<X, G>;
    if (robot_) return RobotRhs<X, G>(gains, chain_gains, held, t1, t, x, dx);
    const Vec2<X> q = x.template head<2>();
    const Vec2<X> dq = x.template tail<2>();
    // sin q2 and cos q2 once for the controller's model and the plant's.
    const X s2 = sin(q(1)), c2 = cos(q(1));
    const ModelTerms<X> plant_terms = TermsAt<X>(plant_source_, s2, c2, q, dq);
    Vec2<R> tau;
    if (mode_->holding) {
      tau = held.template cast<R>();
    } else {
      ControllerInput<X> in;
      in.q = q;
      in.dq = dq;
      in.ref = EvaluateReference(scenario_.reference, t);
      const ModelTerms<X> terms = same_source_ ? plant_terms : TermsAt<X>(controller_source_, s2, c2, q, dq);
      tau = Saturate(scenario_.actuator, ControllerTorque<X>(terms, gains, t, t1, in));
    }
    tau += mode_->disturbance.template cast<R>();
    dx->template head<2>() = dq.template cast<R>();
    dx->template tail<2>() = PlantAcceleration<X>(scenario_.plant, plant_terms, dq, tau);
  }

  // Where the hand-coded right-hand side takes a model's terms from: the
  // paper's or the consistent model, or a robot's planar-pair closed form
  // (planar_pair.h). A robot without one takes the robot path below.
  struct TermSource {
    ModelType type = ModelType::kPaper;
    const PlanarPair* pair = nullptr;  // into the robot, which the options share
  };

  static TermSource SourceOf(ModelType type, const UrdfRobot* robot) {
    TermSource source;
    source.type = type;
    if (robot && robot->planar_pair) source.pair = &*robot->planar_pair;
    return source;
  }

  template <typename X>
  static ModelTerms<X> TermsAt(const TermSource& source, const X& s2, const X& c2, const Vec2<X>& q,
                               const Vec2<X>& dq) {
    if (source.pair) return EvaluatePlanarPairAt<X>(*source.pair, s2, c2, q, dq);
    return EvaluateModelAt<X>(source.type, s2, c2, dq);
  }

  // ---- The robot path (a URDF plant or controller model without a planar pair) ----
  // Defined in src/simulation/simulator.cc and instantiated there for the
  // scalars in use (SCARATUNE_ROBOT_INSTANTIATE): RNEA, CRBA, dH/dq and the
  // chain laws are compiled once, not in every translation unit that simulates.

  template <typename X>
  static JointVector<X> Joints(const Vec2<X>& v);

  // The terms of a robot's model that the law `type` needs (chain_laws.h).
  template <typename X>
  static ChainModelTerms<X> RobotTerms(const UrdfRobot& robot, const Vec2<X>& q, const Vec2<X>& dq,
                                       ControllerType type);

  // The chain laws' torque before saturation on the robot's `terms`.
  template <typename X, typename G, typename B>
  static Vec2<Promoted<X, G>> RobotControllerTorque(const ChainModelTerms<X>& terms,
                                                    const ChainControllerParams<G>& gains, double t, const B& t1,
                                                    const Vec2<X>& q, const Vec2<X>& dq, const ReferenceSample& ref);

  // SaturatedControl with a robot controller model.
  Vec2<T> RobotSaturatedControl(double t, const Vec4<T>& x, const T& t1) const;

  // AppliedTorqueByChainRule's chain rule on the robot's laws.
  Vec2<T> RobotTorqueByChainRule(double t, const Vec4<T>& x, const Vec4<double>& xv, const Vec4<Jet4>& xj,
                                 const ReferenceSample& ref, const DiscreteState<T>& mode) const;

  // Rhs with a robot plant or controller model: the plant M q̈ = τ − C q̇ − g −
  // friction (PlantAcceleration of M and the bias), the controller the chain
  // laws; a robot both are evaluate its model once.
  template <typename X, typename G>
  void RobotRhs(const ControllerParams<G>& gains, const ChainControllerParams<G>& chain_gains, const Vec2<G>& held,
                const G& t1, double t, const Vec4<X>& x, Vec4<Promoted<X, G>>* dx) const;

  ControllerModel controller_model_;
  ControllerParams<T> controller_;
  ControllerParams<double> values_;   // value parts of controller_
  ControllerParams<Jet4> jet_gains_;  // values_ as constants of the Jacobian's Jets
  ScenarioOptions scenario_;
  TermSource plant_source_, controller_source_;
  bool same_source_ = false;  // the controller's model is the plant's: its terms once
  bool robot_ = false;        // a robot plant or controller model without a planar pair: RobotRhs
  // The gains above as the chain laws take them (set when robot_).
  ChainControllerParams<T> chain_controller_;
  ChainControllerParams<double> chain_values_;
  ChainControllerParams<Jet4> chain_jet_gains_;
  const DiscreteState<T>* mode_ = nullptr;
};

// Segments reserved for a run's dense solution before its first step, so that
// a run of up to this many steps appends without reallocating.
inline constexpr std::size_t kReservedSegments = 1024;

// Every time at which the right-hand side may jump, sorted, within [0, duration].
std::vector<double> Breakpoints(const ScenarioOptions& scenario, const ControllerParams<double>& controller_values,
                                double duration);

template <typename T, typename Integrator>
void RunClosedLoop(ClosedLoop<T>& loop, const SimulationOptions& options, Integrator& integrator,
                   SimulationResult<T>* result) {
  const ScenarioOptions& scenario = loop.scenario();
  const ControllerParams<T>& controller = loop.controller();
  const std::vector<double> breaks = Breakpoints(scenario, ControllerValues(controller), options.duration);
  const bool use_beta = controller.type == ControllerType::kHybrid && controller.beta.has_value();
  const double sample_time = scenario.actuator.sample_time.value_or(0.0);
  std::optional<Sensor<T>> sensor;
  if (scenario.sensor && sample_time > 0.0) sensor.emplace(*scenario.sensor, sample_time);

  Vec4<T> x;
  for (int i = 0; i < 4; ++i) x(i) = T(scenario.initial_state[i]);
  DiscreteState<T> mode;
  mode.t1 = T(controller.t1);
  result->blend_starts.push_back(controller.t1);
  result->modes.reserve(breaks.size() + 8);
  result->solution.segments.reserve(kReservedSegments);

  for (std::size_t b = 0; b + 1 < breaks.size(); ++b) {
    double t = breaks[b];
    const double t_b = breaks[b + 1];
    const double mid = 0.5 * (t + t_b);
    mode.disturbance.setZero();
    for (const Disturbance& d : scenario.disturbances) {
      if (mid >= d.start && (!d.end || mid < *d.end)) mode.disturbance(d.joint) += d.torque;
    }
    if (sample_time > 0.0) {
      const double k = std::round(t / sample_time);
      if (std::abs(t - k * sample_time) <= 1e-9 * std::max(1.0, t) || !mode.holding) {
        mode.held_tau = loop.SaturatedControl(t, sensor ? sensor->Measure(std::lround(k), x) : x, mode.t1);
        mode.holding = true;
      }
    }
    while (true) {
      result->modes.push_back(mode);
      loop.SetMode(&result->modes.back());
      const int mode_index = static_cast<int>(result->modes.size()) - 1;
      AdvanceResult adv;
      if (use_beta) {
        adv = integrator.Advance(loop, t, t_b, mode_index, &x, &result->solution, &result->stats,
                                 [&loop](double tt, const Vec4<T>& xx) { return loop.BetaEvent(tt, xx); });
      } else {
        adv = integrator.Advance(loop, t, t_b, mode_index, &x, &result->solution, &result->stats);
      }
      if (adv.status != SolverStatus::kOk) {
        result->status = adv.status;
        result->t_stop = adv.t;
        result->message = adv.message;
        return;
      }
      if (!adv.event) break;
      t = adv.t;
      // β re-trigger: the blend clock restarts at t_e, which moves with the gains.
      // The state is continuous there, its sensitivities jump by (f₋ − f₊)·dt_e/dp
      // (the jump condition of a state event: Hiskens & Pai, "Trajectory sensitivity
      // analysis of hybrid systems", IEEE TCAS-I 47(2), 2000).
      const T t_e = loop.BetaEventTime(t, x);
      if constexpr (!std::is_same_v<T, double>) {
        Vec4<T> f_before, f_after;
        loop.Derivative(t, x, &f_before);
        DiscreteState<T> after = mode;
        after.t1 = t_e;
        loop.SetMode(&after);
        loop.Derivative(t, x, &f_after);
        const T dt_e = t_e - T(t);  // value 0, derivative parts dt_e/dp
        for (int i = 0; i < 4; ++i) x(i) += (Value(f_before(i)) - Value(f_after(i))) * dt_e;
      }
      mode.t1 = t_e;
      result->blend_starts.push_back(t);
    }
  }
  result->t_stop = options.duration;
}

// Throws std::invalid_argument if the simulation or scenario options fail
// their IsValid (the spec reader rejects such input first, at its pointer),
// with IsValid's message: "Simulate: scenario options: sample_time must be
// positive and finite, got -0.01".
void CheckSimulationOptions(const ScenarioOptions& scenario, const SimulationOptions& options);

template <typename T>
SimulationResult<T> Simulate(const ControllerModel& controller_model, const ControllerParams<T>& controller,
                             const ScenarioOptions& scenario, const SimulationOptions& options) {
  CheckSimulationOptions(scenario, options);
  const auto start = std::chrono::steady_clock::now();
  SimulationResult<T> result;
  ClosedLoop<T> loop(controller_model, controller, scenario);
  if (options.integrator.type == IntegratorType::kRk4) {
    Rk4Integrator<T, 4> integrator(options.integrator);
    RunClosedLoop(loop, options, integrator, &result);
  } else {
    Radau5Integrator<T, 4> integrator(options.integrator);
    RunClosedLoop(loop, options, integrator, &result);
  }
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

// Compiled once, in simulate_instances.cc, for the scalars that the library and its
// tests simulate on (double, and the Jets of 3, 4 and 12 parameters): the
// closed loop's Radau IIA integrator is the heaviest template of the library,
// and every translation unit that simulated used to instantiate it again.
// Another scalar is instantiated where it is used.
// The one list of those scalars, for the declarations here and the
// definitions there: X(scalar) for each.
#define SCARATUNE_SIMULATE_SCALARS(X) \
  X(double) X(ceres::Jet<double, 3>) X(ceres::Jet<double, 4>) X(ceres::Jet<double, 12>)
#define SCARATUNE_SIMULATE_DECLARATION(...)                                                                  \
  extern template SimulationResult<__VA_ARGS__> Simulate(const ControllerModel&, const ControllerParams<__VA_ARGS__>&, \
                                                         const ScenarioOptions&, const SimulationOptions&);
SCARATUNE_SIMULATE_SCALARS(SCARATUNE_SIMULATE_DECLARATION)
#undef SCARATUNE_SIMULATE_DECLARATION

}  // namespace scaratune
