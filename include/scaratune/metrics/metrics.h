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
//   torque_reversals   reversals of tau_j per second of the horizon: crossings from
//                      above +δ_j to below −δ_j or back, δ_j = torque_reversal_band ·
//                      peak_torque_j (sampled at 9 points per step). A torque that
//                      grazes zero, as a settled loop's does at the solver's noise, is
//                      no reversal; with band 0 every sign change counts (zeros skipped)
//   with disturbances, from the first disturbance start t_d:
//   peak_deviation     max_{t ≥ t_d} |e_j|
//   recovery_time      from t_d until |e_j| ≤ disturbance_band holds to the end (null if never)
//   iae_after          ∫_{t_d}^T |e_j| dt
#pragma once

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/core/fields.h"
#include "scaratune/simulation/simulator.h"

namespace scaratune {

struct MetricsOptions {
  double settling_band = 0.02;     // fraction of |S_j|
  double disturbance_band = 1e-3;  // rad
  // δ_j of torque_reversals as a fraction of the run's peak |tau_j|, in [0, 1).
  double torque_reversal_band = 0.01;

  // The one rule (ComputeMetrics checks it, the spec reader reports it).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// The metrics of one joint, on T = double (JointMetrics) or on a
// ceres::Jet (their gradients; ComputeErrorMetrics, PeakTorque). Every
// member has its row in kMetricTable below, which the codecs loop over.
template <typename T>
struct JointMetricsOf {
  std::optional<T> rise_time;         // s
  std::optional<T> settling_time;     // s
  std::optional<T> overshoot;         // percent
  T steady_state_error = T(0.0);      // rad
  T max_abs_error = T(0.0);           // rad
  T iae = T(0.0);                     // rad·s
  T ise = T(0.0);                     // rad²·s
  T itae = T(0.0);                    // rad·s²
  T peak_torque = T(0.0);             // N·m
  T saturation_fraction = T(0.0);     // of the horizon, in [0, 1]
  T torque_reversals = T(0.0);        // 1/s
  std::optional<T> peak_deviation;    // rad
  std::optional<T> recovery_time;     // s
  std::optional<T> iae_after;         // rad·s
};
using JointMetrics = JointMetricsOf<double>;

// The metrics a caller needs, by name (kMetricTable's names). A tuning
// candidate needs only those of its cost terms: the others are not computed
// (each costs a pass over the dense solution).
class MetricSet {
 public:
  static MetricSet All();
  MetricSet() = default;  // empty
  // Returns false if `name` is not a metric name.
  bool Add(const std::string& name);
  bool Has(const std::string& name) const;
  bool HasIndex(std::size_t index) const { return bits_.test(index); }
  void AddIndex(std::size_t index) { bits_.set(index); }
  bool IsAll() const { return bits_ == All().bits_; }
  std::vector<std::string> Names() const;  // in kMetricTable's order
  bool operator==(const MetricSet& other) const { return bits_ == other.bits_; }

  static constexpr std::size_t kCapacity = 32;

 private:
  std::bitset<kCapacity> bits_;  // index in kMetricTable
};

template <typename T>
struct RunMetricsOf {
  std::array<JointMetricsOf<T>, 2> joints;
  T control_energy = T(0.0);  // N²·m²·s
  // A metric of the run goes here, before has_disturbance (kMetricTable's size check counts them).
  bool has_disturbance = false;
  MetricSet computed = MetricSet::All();  // the others hold their defaults, and MetricValue gives nullopt
};
using RunMetrics = RunMetricsOf<double>;

// What a metric is, besides its value (MetricField::flags).
enum MetricFlag : unsigned {
  kStepOnly = 1u << 0,         // defined on a step reference with S_j ≠ 0 only (null otherwise), its gradient too
  kDisturbanceOnly = 1u << 1,  // from the first disturbance's start: null (and not reported) without one
};

// How the round-off of e = q − qd (about 1e-14 rad) shows in a metric: the
// floor of its regression tolerance (regress.cc).
enum class MetricRoundOff {
  kNone,                   // times, torques, fractions: rtol alone
  kError,                  // a size of e: 1e-14 rad
  kErrorIntegral,          // ∫|e| dt: 1e-14·T
  kTimeWeightedIntegral,   // ∫t|e| dt: 1e-14·T²
  kSquareIntegral,         // ∫e² dt: (2·max|e|·1e-14 + 1e-28)·T
  kPercentOfStep,          // 100·e/|S| of a unit step: 1e-12 %, and its atol follows rtol
  kCountPerSecond,         // events per second: one event, 1/T
};

// One metric: its name (in JSON, journals, studies' terms), unit, flags and
// member. A metric is per joint (a member of JointMetricsOf, plain or null-
// able) or of the run (a member of RunMetricsOf).
template <typename T>
struct MetricField {
  const char* name;
  const char* unit;  // for headers: "s", "%", "rad", ...; "" for a fraction
  unsigned flags;    // MetricFlag
  MetricRoundOff round_off;
  const char* no_gradient;  // why it has no gradient (after its name, for messages); nullptr if it has one
  T JointMetricsOf<T>::*value = nullptr;  // exactly one of these three is set
  std::optional<T> JointMetricsOf<T>::*nullable = nullptr;
  T RunMetricsOf<T>::*run = nullptr;
  // Raised when the metric's definition changes (its values mean something
  // else): the table's fingerprint, and so the formats that store the values,
  // change with it.
  int revision = 1;

  constexpr MetricField(const char* n, const char* u, unsigned f, MetricRoundOff r, const char* g,
                        T JointMetricsOf<T>::*member, int rev = 1)
      : name(n), unit(u), flags(f), round_off(r), no_gradient(g), value(member), revision(rev) {}
  constexpr MetricField(const char* n, const char* u, unsigned f, MetricRoundOff r, const char* g,
                        std::optional<T> JointMetricsOf<T>::*member, int rev = 1)
      : name(n), unit(u), flags(f), round_off(r), no_gradient(g), nullable(member), revision(rev) {}
  constexpr MetricField(const char* n, const char* u, unsigned f, MetricRoundOff r, const char* g,
                        T RunMetricsOf<T>::*member, int rev = 1)
      : name(n), unit(u), flags(f), round_off(r), no_gradient(g), run(member), revision(rev) {}

  constexpr bool per_joint() const { return run == nullptr; }
  constexpr bool is_nullable() const { return nullable != nullptr; }
  constexpr bool step_only() const { return (flags & kStepOnly) != 0; }
  constexpr bool disturbance_only() const { return (flags & kDisturbanceOnly) != 0; }
  constexpr bool differentiable() const { return no_gradient == nullptr; }

  // The value (nullopt if null) of a per-joint metric; `computed` is not consulted.
  std::optional<T> Of(const JointMetricsOf<T>& m) const {
    if (nullable) return m.*nullable;
    return m.*value;
  }
  // Joint j's value (a metric of the run ignores j).
  std::optional<T> Of(const RunMetricsOf<T>& m, int j) const {
    if (run) return m.*run;
    return Of(m.joints[static_cast<std::size_t>(j)]);
  }
  // Sets the value; nullopt makes a nullable metric null and leaves a plain one as it is.
  void Set(JointMetricsOf<T>* m, const std::optional<T>& v) const {
    if (nullable) {
      m->*nullable = v;
    } else if (v) {
      m->*value = *v;
    }
  }
  void Set(RunMetricsOf<T>* m, int j, const std::optional<T>& v) const {
    if (run) {
      if (v) m->*run = *v;
    } else {
      Set(&m->joints[static_cast<std::size_t>(j)], v);
    }
  }
};

inline constexpr const char* kHasGradient = nullptr;
inline constexpr const char* kNoUsefulGradient = "is piecewise constant or counts events: it has no useful gradient";

// Every metric, once. Its index is the metric's bit in MetricSet, and its
// order that of summary.json, the journal, the MPI wire format and the
// regression files (per-joint ones first there). Adding a metric: a member
// above, a row here, its computation in ComputeMetrics (and for a gradient in
// ComputeErrorMetrics), then the journal's and the wire format's versions
// (journal.cc, record_codec.cc: their static_asserts say so).
template <typename T>
inline constexpr MetricField<T> kMetricTable[] = {
    // name               unit        flags             regression floor                       gradient           member
    {"rise_time",          "s",       kStepOnly,        MetricRoundOff::kNone,                 kHasGradient,      &JointMetricsOf<T>::rise_time},
    {"settling_time",      "s",       kStepOnly,        MetricRoundOff::kNone,                 kHasGradient,      &JointMetricsOf<T>::settling_time},
    {"overshoot",          "%",       kStepOnly,        MetricRoundOff::kPercentOfStep,        kHasGradient,      &JointMetricsOf<T>::overshoot},
    {"steady_state_error", "rad",     0,                MetricRoundOff::kError,                kHasGradient,      &JointMetricsOf<T>::steady_state_error},
    {"max_abs_error",      "rad",     0,                MetricRoundOff::kError,                kHasGradient,      &JointMetricsOf<T>::max_abs_error},
    {"iae",                "rad·s",   0,                MetricRoundOff::kErrorIntegral,        kHasGradient,      &JointMetricsOf<T>::iae},
    {"ise",                "rad²·s",  0,                MetricRoundOff::kSquareIntegral,       kHasGradient,      &JointMetricsOf<T>::ise},
    {"itae",               "rad·s²",  0,                MetricRoundOff::kTimeWeightedIntegral, kHasGradient,      &JointMetricsOf<T>::itae},
    {"peak_torque",        "N·m",     0,                MetricRoundOff::kNone,                 kHasGradient,      &JointMetricsOf<T>::peak_torque},
    {"saturation_fraction", "",       0,                MetricRoundOff::kNone,                 kNoUsefulGradient, &JointMetricsOf<T>::saturation_fraction},
    // revision 2: crossings of the band ±torque_reversal_band·peak, no longer every sign change (issue 27)
    {"torque_reversals",   "1/s",     0,                MetricRoundOff::kCountPerSecond,       kNoUsefulGradient, &JointMetricsOf<T>::torque_reversals, 2},
    {"peak_deviation",     "rad",     kDisturbanceOnly, MetricRoundOff::kError,                kHasGradient,      &JointMetricsOf<T>::peak_deviation},
    {"recovery_time",      "s",       kDisturbanceOnly, MetricRoundOff::kNone,                 kHasGradient,      &JointMetricsOf<T>::recovery_time},
    {"iae_after",          "rad·s",   kDisturbanceOnly, MetricRoundOff::kErrorIntegral,        kHasGradient,      &JointMetricsOf<T>::iae_after},
    {"control_energy",     "N²·m²·s", 0,                MetricRoundOff::kNone,                 kHasGradient,      &RunMetricsOf<T>::control_energy},
};

inline constexpr std::size_t kMetricCount = std::size(kMetricTable<double>);

namespace internal {

constexpr std::size_t CountMetrics(bool per_joint, bool nullable) {
  std::size_t n = 0;
  for (const MetricField<double>& f : kMetricTable<double>) n += f.per_joint() == per_joint && f.is_nullable() == nullable;
  return n;
}

constexpr bool NamesAreUnique() {
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (CompareNames(kMetricTable<double>[i].name, kMetricTable<double>[k].name) == 0) return false;
    }
  }
  return true;
}

}  // namespace internal

inline constexpr std::size_t kJointMetricCount = internal::CountMetrics(true, false) + internal::CountMetrics(true, true);

// A member without its row (or a row twice) fails here: the structs hold exactly the table's metrics.
static_assert(sizeof(JointMetrics) == internal::CountMetrics(true, false) * sizeof(double) +
                                          internal::CountMetrics(true, true) * sizeof(std::optional<double>),
              "every member of JointMetricsOf needs its row in kMetricTable");
static_assert(offsetof(RunMetrics, has_disturbance) ==
                  sizeof(std::array<JointMetrics, 2>) + internal::CountMetrics(false, false) * sizeof(double),
              "every metric of RunMetricsOf needs its row in kMetricTable");
static_assert(internal::CountMetrics(false, true) == 0, "a metric of the run is never null");
static_assert(internal::NamesAreUnique(), "two rows of kMetricTable have the same name");
static_assert(kMetricCount <= MetricSet::kCapacity, "MetricSet and the wire format's bit mask hold 32 metrics");

// The index of a metric name in kMetricTable, or kMetricCount if it is none
// (constexpr: `constexpr std::size_t kIae = MetricIndex("iae");`).
constexpr std::size_t MetricIndex(const char* name) {
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    if (CompareNames(kMetricTable<double>[i].name, name) == 0) return i;
  }
  return kMetricCount;
}
// The row of a metric name, or nullptr.
template <typename T = double>
const MetricField<T>* FindMetric(const std::string& name) {
  const std::size_t i = MetricIndex(name.c_str());
  return i < kMetricCount ? &kMetricTable<T>[i] : nullptr;
}

// The names, kinds (plain or nullable per joint, of the run) and revisions
// of the table's rows, in order: what the journal and the wire format store,
// for their versions (a revision 1 adds nothing, so the first formats'
// fingerprints stand).
constexpr std::uint64_t MetricTableFingerprint(std::uint64_t h = kFnvOffset) {
  for (const MetricField<double>& f : kMetricTable<double>) {
    h = FnvByte(FnvText(f.name, h), !f.per_joint() ? 'r' : f.is_nullable() ? 'n' : 'v');
    if (f.revision != 1) h = FnvNumber(static_cast<std::uint64_t>(f.revision), h);
  }
  return h;
}

// The names of the per-joint metrics, in the table's order.
const std::array<const char*, kJointMetricCount>& JointMetricNames();

// A name of kMetricTable.
bool IsMetricName(const std::string& name);
// Those names, comma-separated (for messages).
std::string MetricNameList();

// Unit of a metric name for headers ("s", "%", "rad", "rad·s", "N·m", "1/s",
// "N²·m²·s"; "" for saturation_fraction, a fraction, and for an unknown name).
const char* MetricUnit(const std::string& name);

// A named metric of joint j (0-based; ignored for a metric of the run);
// nullopt if it is null, not computed, or not a metric name.
std::optional<double> MetricValue(const RunMetrics& metrics, const std::string& name, int joint);

// The values of metrics on Jets (their parts dropped), every member.
template <typename T>
RunMetrics ValuesOf(const RunMetricsOf<T>& m) {
  RunMetrics out;
  out.has_disturbance = m.has_disturbance;
  out.computed = m.computed;
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<T>& f = kMetricTable<T>[i];
    const MetricField<double>& to = kMetricTable<double>[i];
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) {
      const std::optional<T> v = f.Of(m, j);
      to.Set(&out, j, v ? std::optional<double>(Value(*v)) : std::nullopt);
    }
  }
  return out;
}

namespace internal {

// The metrics' quadrature on every step: Gauss–Legendre, 5 nodes on [-1, 1]
// (exact for degree 9).
constexpr double kGaussNode[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                  0.9061798459386640};
constexpr double kGaussWeight[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                    0.4786286704993665, 0.2369268850561891};

// Time at the torque limit and reversals of one torque signal, fed one
// integration step at a time (the signal is smooth within a step): a reversal
// is a crossing from above +band to below −band or back (band 0: every sign change).
class TorqueActivity {
 public:
  static constexpr int kSamples = 8;  // sub-intervals per step

  explicit TorqueActivity(std::optional<double> limit, double band = 0.0) : limit_(limit), band_(band) {}

  // tau on the step [a, b], sampled at kSamples + 1 points.
  void AddStep(const std::function<double(double)>& tau, double a, double b);
  double time_at_limit() const { return time_at_limit_; }
  long sign_changes() const { return sign_changes_; }

 private:
  void Sign(double v);

  std::optional<double> limit_;
  double band_;
  double time_at_limit_ = 0.0;
  long sign_changes_ = 0;
  int last_sign_ = 0;
};

}  // namespace internal

RunMetrics ComputeMetrics(const ClosedLoop<double>& loop, const SimulationResult<double>& result,
                          const MetricsOptions& options, const MetricSet& wanted = MetricSet::All());

// The error metrics of a run (ComputeMetrics' definitions) on T = double or
// ceres::Jet<double, N> (N = 3, 4, 12: the gradients use 4 and 12), the type a simulation ran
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
// The members ComputeErrorMetrics computes: all but peak_torque,
// saturation_fraction and torque_reversals (left 0).
template <typename T>
using ErrorMetrics = JointMetricsOf<T>;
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
