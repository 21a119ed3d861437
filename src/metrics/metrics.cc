#include "scaratune/metrics/metrics.h"

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "core/options_check.h"

namespace scaratune {
namespace {

using Seg = Segment<double, 4>;

constexpr int kSamples = 8;  // sub-intervals per step scanned for extrema and crossings

using internal::kGaussNode;
using internal::kGaussWeight;

template <typename F>
auto Gauss(const F& f, double a, double b) {
  using R = decltype(f(a));  // double, or a Jet
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  R sum = R(0.0);
  for (int i = 0; i < 5; ++i) sum += kGaussWeight[i] * f(mid + half * kGaussNode[i]);
  return R(sum * half);
}

double SampleTime(double a, double b, int i) { return i == kSamples ? b : a + (b - a) * i / kSamples; }

// The maximum of f on [a, b] and where it is: scan, then golden-section
// refinement around the best sample.
template <typename F>
std::pair<double, double> ArgMaximum(const F& f, double a, double b) {
  double best = -std::numeric_limits<double>::infinity(), best_t = a;
  int best_i = 0;
  for (int i = 0; i <= kSamples; ++i) {
    const double t = SampleTime(a, b, i);
    const double v = f(t);
    if (v > best) {
      best = v;
      best_t = t;
      best_i = i;
    }
  }
  if (best_i == 0 || best_i == kSamples) return {best_t, best};
  double lo = SampleTime(a, b, best_i - 1), hi = SampleTime(a, b, best_i + 1);
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 40; ++it) {
    if (f1 > f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - r * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + r * (hi - lo);
      f2 = f(x2);
    }
  }
  if (f2 > best && f2 >= f1) return {x2, f2};
  if (f1 > best) return {x1, f1};
  return {best_t, best};
}

template <typename T>
T AbsOf(const T& x) {
  if constexpr (std::is_same_v<T, double>) {
    return std::abs(x);
  } else {
    return Value(x) < 0.0 ? T(-x) : x;
  }
}

// ∫|f|·weight over [a, b], split at the sign changes of f, located on its
// values `value(t)` = Value(f(t)) (f = 0 there: the roots' motion adds
// nothing to a Jet's parts).
template <typename F, typename V, typename W>
auto IntegralOfAbs(const F& f, const V& value, const W& weight, double a, double b) {
  using R = decltype(f(a));  // double, or a Jet
  const auto abs_weighted = [&](double s) { return R(AbsOf(f(s)) * weight(s)); };
  R sum = R(0.0);
  double left = a;
  double f_prev = value(a);
  for (int i = 1; i <= kSamples; ++i) {
    const double t = SampleTime(a, b, i);
    const double fv = value(t);
    if ((f_prev < 0.0 && fv > 0.0) || (f_prev > 0.0 && fv < 0.0)) {
      const double root = internal::LocateRoot(value, SampleTime(a, b, i - 1), f_prev, t, fv);
      sum += Gauss(abs_weighted, left, root);
      left = root;
    }
    f_prev = fv;
  }
  sum += Gauss(abs_weighted, left, b);
  return sum;
}

// Joint j's error on one step of a step response: the dense output minus a
// constant target is a cubic p(θ), θ = (t − t0)/h (integrator.h, Segment),
// so its roots and extrema come from the cubic itself, not from sampling.
// T is double, or a ceres::Jet whose parts are ∂/∂p of the coefficients: the
// roots, critical points and crossings are then located on the value parts,
// and the results carry their derivatives. Those need nothing from the
// motion of a root under ∫|e| (e = 0 there) nor of an interior maximum
// (p′ = 0 there); a crossing time gets the implicit-function rule (Crossing).
template <typename T>
class CubicError {
 public:
  CubicError(const Segment<T, 4>& s, int j, double target) : t0_(s.t0), h_(s.h) {
    for (int k = 0; k < 4; ++k) {
      a_[k] = s.coeff(j, k);
      v_[k] = Value(a_[k]);
    }
    a_[0] -= target;
    v_[0] -= target;
    theta_end_ = s.h > 0.0 ? (s.t_end - s.t0) / s.h : 0.0;
  }

  T operator()(double theta) const { return a_[0] + theta * (a_[1] + theta * (a_[2] + theta * a_[3])); }
  double ValueAt(double theta) const { return v_[0] + theta * (v_[1] + theta * (v_[2] + theta * v_[3])); }

  // max over the step of sign·e (or of |e|): at the ends or a critical point.
  T Maximum(double sign) const {
    return MaxAtBreakpoints([&](const T& p) { return sign * p; });
  }
  T MaxAbs() const {
    return MaxAtBreakpoints([](const T& p) { return Abs(p); });
  }

  // ∫|e| t^order dt over the step (order 0: IAE, 1: ITAE), split at the
  // roots (one at most per monotone piece), each piece in closed form.
  T IntegralOfAbs(int order) const {
    if (Reach() < std::abs(v_[0])) return Abs(Integral(0.0, theta_end_, order));  // no root
    double breaks[4];
    const int n = Breakpoints(breaks);
    T sum = T(0.0);
    double left = 0.0;
    double p_prev = ValueAt(0.0);
    for (int i = 1; i < n; ++i) {
      const double p = ValueAt(breaks[i]);
      if ((p_prev < 0.0 && p > 0.0) || (p_prev > 0.0 && p < 0.0)) {
        const double root = Root(breaks[i - 1], p_prev, breaks[i], p);
        sum += Abs(Integral(left, root, order));
        left = root;
      }
      p_prev = p;
    }
    return sum + Abs(Integral(left, theta_end_, order));
  }
  // The last θ in [θ_from, θ_end] at which |p| > band: θ_end itself if
  // |p(θ_end)| > band; nullopt if |p| ≤ band on the whole range. *crossing
  // (if given) says whether θ is a crossing of ±band rather than θ_end.
  std::optional<double> LastAbove(double band, double theta_from, bool* crossing = nullptr) const {
    if (crossing) *crossing = false;
    if (std::abs(v_[0]) + Reach() <= band) return std::nullopt;
    double breaks[4];
    const int n = Breakpoints(breaks);
    for (int i = n - 1; i > 0; --i) {
      const double v = breaks[i];
      if (v <= theta_from) break;
      const double u = std::max(breaks[i - 1], theta_from);
      const double pv = ValueAt(v);
      if (std::abs(pv) > band) return v;
      const double pu = ValueAt(u);
      if (std::abs(pu) > band) {  // p monotone on [u, v]: one crossing of ±band
        const double level = std::copysign(band, pu);
        if (crossing) *crossing = true;
        return Root(u, pu - level, v, pv - level, level);
      }
    }
    return std::nullopt;
  }

  // The time of a crossing of a constant level at θ, as T: dt/dp =
  // −h (∂p/∂p)/p′(θ), the implicit-function rule (for double, the time).
  T Crossing(double theta) const {
    if constexpr (std::is_same_v<T, double>) {
      return Time(theta);
    } else {
      const double slope = v_[1] + theta * (2.0 * v_[2] + theta * 3.0 * v_[3]);  // dp/dθ
      T out(Time(theta));
      if (slope != 0.0) out.v = (-h_ / slope) * (*this)(theta).v;
      return out;
    }
  }

  double Time(double theta) const { return t0_ + h_ * theta; }
  double theta_end() const { return theta_end_; }

  T IntegralOfSquare() const {
    return h_ * Gauss([&](double th) { const T e = (*this)(th); return T(e * e); }, 0.0, theta_end_);
  }

 private:
  static T Abs(const T& x) {
    if constexpr (std::is_same_v<T, double>) {
      return std::abs(x);
    } else {
      return Value(x) < 0.0 ? -x : x;
    }
  }

  template <typename F>
  T MaxAtBreakpoints(const F& f) const {
    double breaks[4];
    const int n = Breakpoints(breaks);
    T best = T(-std::numeric_limits<double>::infinity());
    for (int i = 0; i < n; ++i) {
      const T candidate = f((*this)(breaks[i]));
      if constexpr (std::is_same_v<T, double>) {
        best = std::max(best, candidate);
      } else {
        if (Value(candidate) > Value(best)) best = candidate;
      }
    }
    return best;
  }

  // A bound on |p(θ) − p(0)| over the step: Σ_k |a_k| θ_end^k.
  double Reach() const {
    return theta_end_ * (std::abs(v_[1]) + theta_end_ * (std::abs(v_[2]) + theta_end_ * std::abs(v_[3])));
  }

  // ∫ e t^order dt for θ in [u, v]: t = t0 + hθ, so h ∫ p (t0 + hθ)^order dθ.
  T Integral(double u, double v, int order) const {
    // Antiderivatives of p and of θ p, vanishing at 0.
    constexpr double k3 = 1.0 / 3.0, k5 = 1.0 / 5.0;  // multiplications: a division per term costs more than the rest
    const auto P0 = [&](double x) { return T(x * (a_[0] + x * (0.5 * a_[1] + x * (k3 * a_[2] + x * 0.25 * a_[3])))); };
    const auto P1 = [&](double x) {
      return T(x * x * (0.5 * a_[0] + x * (k3 * a_[1] + x * (0.25 * a_[2] + x * k5 * a_[3]))));
    };
    const T i0 = P0(v) - P0(u);
    return order == 0 ? T(h_ * i0) : T(h_ * (t0_ * i0 + h_ * (P1(v) - P1(u))));
  }

  // 0, the critical points in (0, θ_end) (roots of p' = a1 + 2 a2 θ + 3 a3 θ²), θ_end.
  int Breakpoints(double breaks[4]) const {
    int n = 0;
    breaks[n++] = 0.0;
    double roots[2];
    const int m = QuadraticRoots(3.0 * v_[3], 2.0 * v_[2], v_[1], roots);
    for (int i = 0; i < m; ++i) {
      if (roots[i] > 0.0 && roots[i] < theta_end_) breaks[n++] = roots[i];
    }
    breaks[n++] = theta_end_;
    return n;
  }

  // The root of p − level in [u, v], where p is monotone and gu = p(u) − level,
  // gv = p(v) − level have opposite signs: Newton, kept inside the shrinking
  // bracket by bisection.
  double Root(double u, double gu, double v, double gv, double level = 0.0) const {
    const bool rising = gv > gu;
    double x = u - gu * (v - u) / (gv - gu);
    for (int it = 0; it < 60; ++it) {
      const double px = ValueAt(x) - level;
      if (px == 0.0) return x;
      ((px > 0.0) == rising ? v : u) = x;
      const double slope = v_[1] + x * (2.0 * v_[2] + x * 3.0 * v_[3]);
      double next = slope != 0.0 ? x - px / slope : 0.5 * (u + v);
      if (!(next > u && next < v)) next = 0.5 * (u + v);
      if (std::abs(next - x) <= 4.0 * std::numeric_limits<double>::epsilon() || next == x) return next;
      x = next;
    }
    return x;
  }

  // Real roots of A θ² + B θ + C, ascending (stable form; A = 0 allowed).
  static int QuadraticRoots(double A, double B, double C, double roots[2]) {
    if (A == 0.0) {
      if (B == 0.0) return 0;
      roots[0] = -C / B;
      return 1;
    }
    const double disc = B * B - 4.0 * A * C;
    if (disc < 0.0) return 0;
    const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
    if (q == 0.0) {
      roots[0] = 0.0;
      return 1;
    }
    roots[0] = std::min(q / A, C / q);
    roots[1] = std::max(q / A, C / q);
    return 2;
  }

  double t0_, h_;
  T a_[4];
  double v_[4];  // value parts of a_
  double theta_end_;
};

// MetricSet indices of the metrics the computations ask for (an unknown name fails to compile).
constexpr std::size_t kRiseTime = MetricIndex("rise_time"), kSettlingTime = MetricIndex("settling_time"),
                      kOvershoot = MetricIndex("overshoot"), kMaxAbsError = MetricIndex("max_abs_error"),
                      kIae = MetricIndex("iae"), kIse = MetricIndex("ise"), kItae = MetricIndex("itae"),
                      kPeakTorque = MetricIndex("peak_torque"), kSaturationFraction = MetricIndex("saturation_fraction"),
                      kTorqueReversals = MetricIndex("torque_reversals"), kPeakDeviation = MetricIndex("peak_deviation"),
                      kRecoveryTime = MetricIndex("recovery_time"), kIaeAfter = MetricIndex("iae_after"),
                      kControlEnergy = MetricIndex("control_energy");
static_assert(kControlEnergy < kMetricCount && kRiseTime < kMetricCount && kIaeAfter < kMetricCount);

class RunProbe {
 public:
  RunProbe(const ClosedLoop<double>& loop, const SimulationResult<double>& result) : loop_(loop), result_(result) {}

  Eigen::Vector2d Torque(const Seg& s, double t) const {
    return loop_.AppliedTorque(t, s.Evaluate(t), result_.modes[s.mode]);
  }

 private:
  const ClosedLoop<double>& loop_;
  const SimulationResult<double>& result_;
};

// First time in [t_from, T] at which f(step, t) ≥ 0, if any, and its step
// (steps of double or of Jets; f reads values).
template <typename S, typename F>
std::optional<std::pair<double, const S*>> FirstCrossing(const std::vector<S>& segs, double t_from, const F& f) {
  for (const S& s : segs) {
    if (s.t_end <= t_from) continue;
    const double a = std::max(s.t0, t_from);
    double t_prev = a, f_prev = f(s, a);
    if (f_prev >= 0.0) return std::make_pair(a, &s);
    for (int i = 1; i <= kSamples; ++i) {
      const double t = SampleTime(a, s.t_end, i);
      const double fv = f(s, t);
      if (fv >= 0.0) {
        return std::make_pair(internal::LocateRoot([&](double u) { return f(s, u); }, t_prev, f_prev, t, fv), &s);
      }
      t_prev = t;
      f_prev = fv;
    }
  }
  return std::nullopt;
}

// Last time in [t_from, T] at which f > 0 (f ≤ 0 from then on), with the step
// it lies on; t_from (and no step) if f is never positive; nullopt if f > 0 at
// the end. f is evaluated on values.
template <typename S, typename F>
std::optional<std::pair<double, const S*>> LastExit(const std::vector<S>& segs, double t_from, const F& f) {
  using Exit = std::pair<double, const S*>;
  if (segs.empty()) return std::nullopt;
  if (f(segs.back(), segs.back().t_end) > 0.0) return std::nullopt;
  for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
    const S& s = *it;
    if (s.t_end <= t_from) break;
    const double a = std::max(s.t0, t_from);
    double next_t = s.t_end, next_f = f(s, s.t_end);
    for (int i = kSamples - 1; i >= 0; --i) {
      const double t = SampleTime(a, s.t_end, i);
      const double fv = f(s, t);
      if (fv > 0.0) return Exit{internal::LocateRoot([&](double u) { return f(s, u); }, t, fv, next_t, next_f), &s};
      next_t = t;
      next_f = fv;
    }
  }
  return Exit{t_from, nullptr};
}

// LastExit for joint j of a step response: the last time in [t_from, T] at
// which |e_j| > band; t_from if never; nullopt if |e_j| > band at the end.
// As T: a crossing carries dt/dp (CubicError::Crossing); t_from does not move.
template <typename T>
std::optional<T> LastExitOfStep(const std::vector<Segment<T, 4>>& segs, int j, double target, double t_from,
                                double band) {
  if (segs.empty()) return std::nullopt;
  {
    const CubicError<T> last(segs.back(), j, target);
    if (std::abs(last.ValueAt(last.theta_end())) > band) return std::nullopt;
  }
  for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
    if (it->t_end <= t_from) break;
    const CubicError<T> p(*it, j, target);
    const double theta_from = it->t0 < t_from ? (t_from - it->t0) / it->h : 0.0;
    bool crossing = false;
    if (const std::optional<double> theta = p.LastAbove(band, theta_from, &crossing)) {
      return crossing ? p.Crossing(*theta) : T(p.Time(*theta));
    }
  }
  return T(t_from);
}

}  // namespace

namespace internal {

void TorqueActivity::AddStep(const std::function<double(double)>& tau, double a, double b) {
  const double threshold = limit_ ? *limit_ * (1.0 - 1e-9) : 0.0;
  const auto at_limit = [&](double t) { return std::abs(tau(t)) >= threshold; };
  double t_prev = a, v_prev = tau(a);
  bool in_prev = limit_ && std::abs(v_prev) >= threshold;
  Sign(v_prev);
  for (int i = 1; i <= kSamples; ++i) {
    const double t = i == kSamples ? b : a + (b - a) * i / kSamples;
    const double v = tau(t);
    const bool in = limit_ && std::abs(v) >= threshold;
    Sign(v);
    if (in_prev && in) {
      time_at_limit_ += t - t_prev;
    } else if (in_prev != in) {
      // Bisection: at the limit the clamped torque is flat, which stalls regula falsi.
      double lo = t_prev, hi = t;
      for (int it = 0; it < 48; ++it) {
        const double mid = 0.5 * (lo + hi);
        (at_limit(mid) == in_prev ? lo : hi) = mid;
      }
      const double edge = 0.5 * (lo + hi);
      time_at_limit_ += in_prev ? edge - t_prev : t - edge;
    }
    t_prev = t;
    in_prev = in;
  }
}

void TorqueActivity::Sign(double v) {
  if (!(std::abs(v) > band_)) return;  // inside the band: the side stays the last one left
  const int s = v > 0.0 ? 1 : -1;
  if (last_sign_ != 0 && s != last_sign_) ++sign_changes_;
  last_sign_ = s;
}

}  // namespace internal

bool MetricsOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  const auto fail = [&](const char* name, const char* rule, double value) { return check.Fail(name, rule, value); };
  if (!(settling_band > 0.0 && settling_band < 1.0)) {
    return fail("settling_band", "settling_band must be a fraction in (0, 1)", settling_band);
  }
  if (!(disturbance_band > 0.0) || !std::isfinite(disturbance_band)) {
    return fail("disturbance_band", "disturbance_band must be a positive finite number", disturbance_band);
  }
  if (!(torque_reversal_band >= 0.0 && torque_reversal_band < 1.0)) {
    return fail("torque_reversal_band", "torque_reversal_band must be a fraction in [0, 1)", torque_reversal_band);
  }
  return true;
}

const std::array<const char*, kJointMetricCount>& JointMetricNames() {
  static const std::array<const char*, kJointMetricCount> names = [] {
    std::array<const char*, kJointMetricCount> out{};
    std::size_t k = 0;
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (f.per_joint()) out[k++] = f.name;
    }
    return out;
  }();
  return names;
}

bool IsMetricName(const std::string& name) { return MetricIndex(name.c_str()) < kMetricCount; }

std::string MetricNameList() {
  std::string list;
  for (const MetricField<double>& f : kMetricTable<double>) list += std::string(list.empty() ? "" : ", ") + f.name;
  return list;
}

const char* MetricUnit(const std::string& name) {
  const MetricField<double>* f = FindMetric(name);
  return f ? f->unit : "";
}

MetricSet MetricSet::All() {
  MetricSet set;
  for (std::size_t i = 0; i < kMetricCount; ++i) set.bits_.set(i);
  return set;
}

bool MetricSet::Add(const std::string& name) {
  const std::size_t i = MetricIndex(name.c_str());
  if (i >= kMetricCount) return false;
  bits_.set(i);
  return true;
}

std::vector<std::string> MetricSet::Names() const {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    if (bits_.test(i)) names.push_back(kMetricTable<double>[i].name);
  }
  return names;
}

bool MetricSet::Has(const std::string& name) const {
  const std::size_t i = MetricIndex(name.c_str());
  return i < kMetricCount && bits_.test(i);
}

std::optional<double> MetricValue(const RunMetrics& m, const std::string& name, int joint) {
  const std::size_t i = MetricIndex(name.c_str());
  if (i >= kMetricCount || !m.computed.HasIndex(i)) return std::nullopt;
  return kMetricTable<double>[i].Of(m, joint);
}

RunMetrics ComputeMetrics(const ClosedLoop<double>& loop, const SimulationResult<double>& result,
                          const MetricsOptions& options, const MetricSet& wanted) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("ComputeMetrics: " + error);
  RunMetrics m;
  m.computed = wanted;
  const auto want = [&](std::size_t bit) { return wanted.HasIndex(bit); };
  const std::vector<Seg>& segs = result.solution.segments;
  if (segs.empty()) return m;
  const RunProbe probe(loop, result);
  const ScenarioOptions& scenario = loop.scenario();
  m.has_disturbance = !scenario.disturbances.empty();

  // The error metrics: the same code as on Jets (ComputeErrorMetrics), so a
  // gradient evaluation's values are these bit for bit.
  m.joints = ComputeErrorMetrics(result, scenario, options, wanted);
  if (want(kControlEnergy)) m.control_energy = ControlEnergy(loop, result);
  // The peak torque is also the scale of torque_reversals' band.
  std::array<double, 2> peak{0.0, 0.0};
  if (want(kPeakTorque) || want(kTorqueReversals)) peak = PeakTorque(loop, result);
  if (want(kPeakTorque)) {
    for (int j = 0; j < 2; ++j) m.joints[j].peak_torque = peak[j];
  }
  for (int j = 0; j < 2; ++j) {
    JointMetrics& jm = m.joints[j];
    if (want(kSaturationFraction) || want(kTorqueReversals)) {
      const auto& limit = scenario.actuator.torque_limit;
      internal::TorqueActivity activity(limit ? std::optional<double>((*limit)[j]) : std::nullopt,
                                        options.torque_reversal_band * peak[j]);
      for (const Seg& s : segs) activity.AddStep([&](double t) { return probe.Torque(s, t)(j); }, s.t0, s.t_end);
      const double horizon = segs.back().t_end - segs.front().t0;
      if (horizon > 0.0) {
        jm.saturation_fraction = activity.time_at_limit() / horizon;
        jm.torque_reversals = static_cast<double>(activity.sign_changes()) / horizon;
      }
    }
  }
  return m;
}

template <typename T>
T ControlEnergy(const ClosedLoop<T>& loop, const SimulationResult<T>& result) {
  T energy = T(0.0);
  for (const Segment<T, 4>& s : result.solution.segments) {
    const auto u_squared = [&](double t) {
      return T(loop.AppliedTorqueByChainRule(t, s.Evaluate(t), result.modes[s.mode]).squaredNorm());
    };
    energy += Gauss(u_squared, s.t0, s.t_end);
  }
  return energy;
}

// Joint j of the dense output on step s at t, from the value parts only
// (the same operations as Segment::Evaluate, so the same bits).
template <typename T>
double StateValue(const Segment<T, 4>& s, int j, double t) {
  const double theta = (t - s.t0) / s.h;
  return Value(s.coeff(j, 0)) +
         theta * (Value(s.coeff(j, 1)) + theta * (Value(s.coeff(j, 2)) + theta * Value(s.coeff(j, 3))));
}

// The time t of a crossing by joint j on step s of a level moving at
// `level_rate`, as T: dt/dp = −(∂q_j/∂p)/(q̇_j − level_rate) there, the
// implicit-function rule (for double, t).
template <typename T>
T StateCrossing(const Segment<T, 4>& s, int j, double t, double level_rate = 0.0) {
  if constexpr (std::is_same_v<T, double>) {
    return t;
  } else {
    const double theta = (t - s.t0) / s.h;
    const double rate =
        (Value(s.coeff(j, 1)) + theta * (2.0 * Value(s.coeff(j, 2)) + theta * 3.0 * Value(s.coeff(j, 3)))) / s.h -
        level_rate;
    T out(t);
    if (rate != 0.0) out.v = (-1.0 / rate) * s.Evaluate(t)(j).v;
    return out;
  }
}

// Long: one walk per joint over the segments feeds every error metric at once (the wanted flags and the
// disturbance window shared); the metric table of issue 25 item 2 reshapes it, so it is not split here.
template <typename T>
std::array<ErrorMetrics<T>, 2> ComputeErrorMetrics(const SimulationResult<T>& result, const ScenarioOptions& scenario,
                                                   const MetricsOptions& options, const MetricSet& wanted) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("ComputeErrorMetrics: " + error);
  std::array<ErrorMetrics<T>, 2> out;
  const std::vector<Segment<T, 4>>& segs = result.solution.segments;
  if (segs.empty()) return out;
  const bool is_step = scenario.reference.type == ReferenceType::kStep;
  const auto by_value = [](const T& a, const T& b) { return Value(b) > Value(a) ? b : a; };
  const auto want = [&](std::size_t bit) { return wanted.HasIndex(bit); };
  std::optional<double> t_d;  // the first disturbance's start (a breakpoint: a step starts there)
  for (const Disturbance& d : scenario.disturbances) {
    if (!t_d || d.start < *t_d) t_d = d.start;
  }
  const bool want_after = t_d && (want(kIaeAfter) || want(kPeakDeviation));
  const bool want_iae = want(kIae), want_itae = want(kItae), want_ise = want(kIse), want_max = want(kMaxAbsError);
  for (int j = 0; j < 2; ++j) {
    ErrorMetrics<T>& m = out[j];
    const double target = scenario.reference.target[j];
    m.ise = m.iae = m.itae = m.max_abs_error = T(0.0);
    for (const Segment<T, 4>& s : segs) {
      const bool after = want_after && s.t0 >= *t_d - 1e-15;
      if (!(want_iae || want_itae || want_ise || want_max || after)) continue;
      T iae = T(0.0), max_abs = T(0.0);
      if (is_step) {
        const CubicError<T> p(s, j, target);
        if (want_iae || after) iae = p.IntegralOfAbs(0);
        if (want_max || after) max_abs = p.MaxAbs();
        if (want_itae) m.itae += p.IntegralOfAbs(1);
        if (want_ise) m.ise += p.IntegralOfSquare();
      } else {
        const auto e = [&](double t) { return T(s.Evaluate(t)(j) - EvaluateReference(scenario.reference, t).qd(j)); };
        const auto e_value = [&](double t) {
          return StateValue(s, j, t) - EvaluateReference(scenario.reference, t).qd(j);
        };
        if (want_iae || after) iae = IntegralOfAbs(e, e_value, [](double) { return 1.0; }, s.t0, s.t_end);
        if (want_max || after) {
          // The envelope rule: the maximum's parts are those at the located maximum.
          max_abs = AbsOf(e(ArgMaximum([&](double t) { return std::abs(e_value(t)); }, s.t0, s.t_end).first));
        }
        if (want_itae) m.itae += IntegralOfAbs(e, e_value, [](double t) { return t; }, s.t0, s.t_end);
        if (want_ise) m.ise += Gauss([&](double t) { const T v = e(t); return T(v * v); }, s.t0, s.t_end);
      }
      if (want_iae) m.iae += iae;
      if (want_max) m.max_abs_error = by_value(m.max_abs_error, max_abs);
      if (after) {
        m.iae_after = m.iae_after.value_or(T(0.0)) + iae;
        m.peak_deviation = by_value(m.peak_deviation.value_or(T(0.0)), max_abs);
      }
    }
    {
      const Segment<T, 4>& last = segs.back();
      const T e_end = T(last.Evaluate(last.t_end)(j) - EvaluateReference(scenario.reference, last.t_end).qd(j));
      m.steady_state_error = AbsOf(e_end);
    }
    if (want_after && !m.iae_after) {  // a disturbance at or after the horizon
      m.iae_after = T(0.0);
      m.peak_deviation = m.steady_state_error;
    }
    if (!is_step) {
      // Off a step the recovery time has no closed form on the cubics: the
      // last exit from the band is located by sampling, on values, and as T
      // by the implicit-function rule with ė = q̇_j − q̇d_j there.
      if (t_d && want(kRecoveryTime)) {
        const double band = options.disturbance_band;
        const auto outside = [&](const Segment<T, 4>& s, double t) {
          return std::abs(StateValue(s, j, t) - EvaluateReference(scenario.reference, t).qd(j)) - band;
        };
        if (const auto exit = LastExit(segs, *t_d, outside)) {
          const auto [t_exit, step] = *exit;
          const T at = step ? StateCrossing(*step, j, t_exit, EvaluateReference(scenario.reference, t_exit).dqd(j))
                            : T(t_exit);
          m.recovery_time = at - *t_d;
        }
      }
      continue;
    }
    if (t_d && want(kRecoveryTime)) {
      if (const std::optional<T> exit = LastExitOfStep<T>(segs, j, target, *t_d, options.disturbance_band)) {
        m.recovery_time = *exit - *t_d;
      }
    }
    const double q0 = scenario.initial_state[j];
    const double S = target - q0;
    if (S == 0.0) continue;
    if (want(kRiseTime)) {  // ComputeMetrics' crossings of 10 % and 90 % of S, on the values
      const auto first = [&](double level) {
        return FirstCrossing(segs, 0.0, [&](const Segment<T, 4>& s, double t) {
          return (StateValue(s, j, t) - q0) / S - level;
        });
      };
      const auto t10 = first(0.1), t90 = first(0.9);
      if (t10 && t90) {
        m.rise_time = StateCrossing(*t90->second, j, t90->first) - StateCrossing(*t10->second, j, t10->first);
      }
    }
    if (want(kSettlingTime)) {
      m.settling_time = LastExitOfStep<T>(segs, j, target, 0.0, options.settling_band * std::abs(S));
    }
    if (want(kOvershoot)) {
      const double sign = S > 0.0 ? 1.0 : -1.0;
      T peak = T(-std::numeric_limits<double>::infinity());
      for (const Segment<T, 4>& s : segs) peak = by_value(peak, CubicError<T>(s, j, target).Maximum(sign));
      // max(0, peak): at 0 the overshoot is not differentiable, and its parts are those of the side taken.
      m.overshoot = T(100.0 * (Value(peak) > 0.0 ? peak : T(0.0)) / std::abs(S));
    }
  }
  return out;
}

template <typename T>
std::array<T, 2> PeakTorque(const ClosedLoop<T>& loop, const SimulationResult<T>& result) {
  // The maximum is located on the values: by the double loop of the same
  // gains, which for T = double is `loop` itself.
  const ClosedLoop<double>* values = nullptr;
  std::optional<ClosedLoop<double>> copy;
  if constexpr (std::is_same_v<T, double>) {
    values = &loop;
  } else {
    values = &copy.emplace(loop.controller_model(), ControllerValues(loop.controller()), loop.scenario());
  }
  std::array<T, 2> peak{T(0.0), T(0.0)};
  for (const Segment<T, 4>& s : result.solution.segments) {
    const DiscreteState<T>& mode = result.modes[s.mode];
    DiscreteState<double> mode_value;
    mode_value.t1 = Value(mode.t1);
    mode_value.holding = mode.holding;
    mode_value.held_tau << Value(mode.held_tau(0)), Value(mode.held_tau(1));
    mode_value.disturbance = mode.disturbance;
    const auto state = [&](double t) {
      Eigen::Vector4d x;
      for (int i = 0; i < 4; ++i) x(i) = StateValue(s, i, t);
      return x;
    };
    for (int j = 0; j < 2; ++j) {
      const auto [t_max, v] = ArgMaximum(
          [&](double t) { return std::abs(values->AppliedTorque(t, state(t), mode_value)(j)); }, s.t0, s.t_end);
      if (!(v > Value(peak[j]))) continue;
      if constexpr (std::is_same_v<T, double>) {
        peak[j] = v;
      } else {
        peak[j] = AbsOf(T(loop.AppliedTorque(t_max, s.Evaluate(t_max), mode)(j)));  // the envelope rule
      }
    }
  }
  return peak;
}

std::string WhyNoGradient(const std::string& metric, ReferenceType reference) {
  const MetricField<double>* f = FindMetric(metric);
  if (!f) return "\"" + metric + "\" has no gradient";
  if (!f->differentiable()) return metric + " " + f->no_gradient;
  if (f->step_only() && reference != ReferenceType::kStep) return metric + " has a gradient only on a step reference";
  return "";
}

template std::array<ErrorMetrics<double>, 2> ComputeErrorMetrics(const SimulationResult<double>&,
                                                                 const ScenarioOptions&, const MetricsOptions&,
                                                                 const MetricSet&);
template double ControlEnergy(const ClosedLoop<double>&, const SimulationResult<double>&);
template std::array<double, 2> PeakTorque(const ClosedLoop<double>&, const SimulationResult<double>&);
#define SCARATUNE_ERROR_METRICS(N)                                                                         \
  template std::array<ErrorMetrics<ceres::Jet<double, N>>, 2> ComputeErrorMetrics(                         \
      const SimulationResult<ceres::Jet<double, N>>&, const ScenarioOptions&, const MetricsOptions&,      \
      const MetricSet&);                                                                                   \
  template ceres::Jet<double, N> ControlEnergy(const ClosedLoop<ceres::Jet<double, N>>&,                   \
                                               const SimulationResult<ceres::Jet<double, N>>&);           \
  template std::array<ceres::Jet<double, N>, 2> PeakTorque(const ClosedLoop<ceres::Jet<double, N>>&,       \
                                                           const SimulationResult<ceres::Jet<double, N>>&);
// The widths the library's gradients use (GradientEvaluator: 4 and 12) and the tests' 3; each
// width costs about 9 s of compile time here (the robot right-hand side included).
SCARATUNE_ERROR_METRICS(3)
SCARATUNE_ERROR_METRICS(4)
SCARATUNE_ERROR_METRICS(12)
#undef SCARATUNE_ERROR_METRICS

}  // namespace scaratune
