// Performance metrics of one closed-loop run, computed on the continuous
// (dense) solution: crossing times are roots of the dense output, integrals
// use Gauss–Legendre quadrature on every step (split at the zero crossings of
// the error for ∫|e|), so no metric depends on the CSV output grid.
// Definitions (e_j = q_j − qd_j; S_j = target_j − q_j(0) for step references):
//   rise_time          t(90 % of S_j) − t(10 % of S_j), null if 90 % is never reached
//   settling_time      time after which |e_j| ≤ band·|S_j| holds to the end, null if never
//   overshoot          100·max(0, max_t sign(S_j)(q_j − target_j))/|S_j|, percent
//   (the three above are null when S_j = 0 or the reference is not a step)
//   steady_state_error |e_j(T)|;  max_abs_error max_t |e_j|
//   iae ∫|e_j| dt,  ise ∫e_j² dt,  itae ∫t|e_j| dt
//   peak_torque        max_t |tau_j| of the applied torque (after saturation and
//                      hold, without disturbances); control_energy ∫ tauᵀtau dt
//   saturation_fraction share of [0, T] with |tau_j| at the torque limit (within
//                      1e-9 relative; entry and exit located by bisection); 0 without a limit
//   torque_reversals   sign changes of tau_j per second of the horizon (sampled at
//                      9 points per step, zeros skipped)
//   with disturbances, from the first disturbance start t_d:
//   peak_deviation     max_{t ≥ t_d} |e_j|
//   recovery_time      from t_d until |e_j| ≤ disturbance_band holds to the end (null if never)
//   iae_after          ∫_{t_d}^T |e_j| dt
#pragma once

#include <array>
#include <functional>
#include <bitset>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/simulation/simulator.h"

namespace scaratune {

struct MetricsOptions {
  double settling_band = 0.02;     // fraction of |S_j|
  double disturbance_band = 1e-3;  // rad

  // The one rule (ComputeMetrics checks it, the spec reader reports it).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct JointMetrics {
  std::optional<double> rise_time;      // s
  std::optional<double> settling_time;  // s
  std::optional<double> overshoot;      // percent
  double steady_state_error = 0.0;      // rad
  double max_abs_error = 0.0;           // rad
  double iae = 0.0;                     // rad·s
  double ise = 0.0;                     // rad²·s
  double itae = 0.0;                    // rad·s²
  double peak_torque = 0.0;             // N·m
  double saturation_fraction = 0.0;     // of the horizon, in [0, 1]
  double torque_reversals = 0.0;        // 1/s
  std::optional<double> peak_deviation;  // rad
  std::optional<double> recovery_time;   // s
  std::optional<double> iae_after;       // rad·s
};

// Metric names in JSON order; per-joint ones first.
const std::array<const char*, 14>& JointMetricNames();

// The metrics a caller needs, by name (JointMetricNames() entries and
// "control_energy"). A tuning candidate needs only those of its cost terms:
// the others are not computed (each costs a pass over the dense solution).
class MetricSet {
 public:
  static MetricSet All();
  MetricSet() = default;  // empty
  // Returns false if `name` is not a metric name.
  bool Add(const std::string& name);
  bool Has(const std::string& name) const;
  bool HasIndex(std::size_t index) const { return bits_.test(index); }
  bool IsAll() const { return bits_ == All().bits_; }
  std::vector<std::string> Names() const;  // in JointMetricNames() order, then control_energy
  bool operator==(const MetricSet& other) const { return bits_ == other.bits_; }

 private:
  std::bitset<32> bits_;  // index in JointMetricNames(), then control_energy
};

struct RunMetrics {
  std::array<JointMetrics, 2> joints;
  double control_energy = 0.0;  // N²·m²·s
  bool has_disturbance = false;
  MetricSet computed = MetricSet::All();  // the others hold their defaults, and MetricValue gives nullopt
};

// A JointMetricNames() entry or "control_energy".
bool IsMetricName(const std::string& name);
// Those names, comma-separated (for messages).
std::string MetricNameList();

// Unit of a metric name for headers ("s", "%", "rad", "rad·s", "N·m", "1/s",
// "N²·m²·s"; "" for saturation_fraction, a fraction).
const char* MetricUnit(const std::string& name);

// A named metric of joint j (0-based), or of the run ("control_energy");
// nullopt if it is null, not computed, or not a metric name.
std::optional<double> MetricValue(const RunMetrics& metrics, const std::string& name, int joint);

namespace internal {

// The metrics' quadrature on every step: Gauss–Legendre, 5 nodes on [-1, 1]
// (exact for degree 9).
constexpr double kGaussNode[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                  0.9061798459386640};
constexpr double kGaussWeight[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                    0.4786286704993665, 0.2369268850561891};

// Time at the torque limit and sign changes of one torque signal, fed one
// integration step at a time (the signal is smooth within a step).
class TorqueActivity {
 public:
  static constexpr int kSamples = 8;  // sub-intervals per step

  explicit TorqueActivity(std::optional<double> limit) : limit_(limit) {}

  // tau on the step [a, b], sampled at kSamples + 1 points.
  void AddStep(const std::function<double(double)>& tau, double a, double b);
  double time_at_limit() const { return time_at_limit_; }
  long sign_changes() const { return sign_changes_; }

 private:
  void Sign(double v);

  std::optional<double> limit_;
  double time_at_limit_ = 0.0;
  long sign_changes_ = 0;
  int last_sign_ = 0;
};

}  // namespace internal

RunMetrics ComputeMetrics(const ClosedLoop<double>& loop, const SimulationResult<double>& result,
                          const MetricsOptions& options, const MetricSet& wanted = MetricSet::All());

// The error metrics of a run (ComputeMetrics' definitions) on T = double or
// ceres::Jet<double, N> (N = 1, 2, 3, 4, 6, 8, 12), the type a simulation ran
// on: with Jets, whose parts are ∂/∂p of the parameters the simulation
// carried, each metric comes with its gradient, on the same dense solution
// and the same quadrature as the values:
//  - ∫|e|, ∫t|e| split at the roots, which are located on the values (the
//    integrand vanishes there, so their motion adds nothing);
//  - max |e| and the overshoot at the located maximum (an end of a step or a
//    critical point: the envelope rule);
//  - the rise, settling and recovery times by the implicit-function rule at
//    the located crossings, dt*/dp = −(∂e/∂p)/ė (the disturbance's start
//    does not move).
// On a step reference, e is a cubic on each step and all of this is in
// closed form; on another reference roots, maxima and the recovery time's
// crossing are located by sampling on the values (ė = q̇ − q̇d there), and the
// rise and settling times and the overshoot are null (as in JointMetrics). A tie
// between two maxima, or an overshoot of exactly 0, is a kink: the parts are
// those of the side taken.
template <typename T>
struct ErrorMetrics {
  T ise = T(0.0), iae = T(0.0), itae = T(0.0), max_abs_error = T(0.0), steady_state_error = T(0.0);
  std::optional<T> rise_time;      // null as in JointMetrics (90 % never reached, or S_j = 0)
  std::optional<T> settling_time;  // null as in JointMetrics (never settles, or S_j = 0)
  std::optional<T> overshoot;      // null if S_j = 0
  std::optional<T> iae_after, peak_deviation, recovery_time;  // with a disturbance, as in JointMetrics
};
// Only the `wanted` ones are computed (the others hold their defaults), but
// the steady-state error always is.
template <typename T>
std::array<ErrorMetrics<T>, 2> ComputeErrorMetrics(const SimulationResult<T>& result, const ScenarioOptions& scenario,
                                                   const MetricsOptions& options,
                                                   const MetricSet& wanted = MetricSet::All());
// ∫ tauᵀtau dt of the applied torque (ComputeMetrics' control_energy), with
// its gradient on Jets: tau depends on the state's and the gains' parts.
template <typename T>
T ControlEnergy(const ClosedLoop<T>& loop, const SimulationResult<T>& result);

// max_t |tau_j| of the applied torque per joint (ComputeMetrics'
// peak_torque), with its gradient on Jets at the maximum located on the
// values (the envelope rule). At the torque limit the clamp's parts are zero:
// a kink (GradientEvaluator reports it).
template <typename T>
std::array<T, 2> PeakTorque(const ClosedLoop<T>& loop, const SimulationResult<T>& result);

// "" if ComputeErrorMetrics, ControlEnergy or PeakTorque give `metric`'s gradient on a
// reference of this type; otherwise why not, for messages.
std::string WhyNoGradient(const std::string& metric, ReferenceType reference);

}  // namespace scaratune
