// Sensor between plant and a sampled (digital) controller: at each sample
// instant k·sample_time the controller sees, instead of the true state,
//   q_m  = Q_r(q + n_q)                encoder: additive noise, then quantisation
//                                      to the resolution r (mid-tread, r·round(v/r))
//   dq_m = dq + n_dq                   "measured" velocity, or
//   dq_m = (q_m[k] − q_m[k−1])/Ts + n_dq  "difference" (q_m[−1] := q_m[0], so dq_m[0] = n_dq)
// delayed by `delay` samples (the reading of instant k − delay; before the first
// `delay` instants, the reading of instant 0).
//
// Noise is Gaussian, drawn from a counter-based generator keyed by (seed,
// uncertainty sample index, scenario index, sample instant, channel): a pure
// function of those numbers, so results never depend on threads, ranks or the
// order of evaluation, and no generator state is carried anywhere.
//
// A zero standard deviation or resolution adds nothing (the term is skipped),
// so a sensor with all zeros and no delay gives bit for bit the run without one.
// For Jet states the noise and the quantisation step enter as constants: the
// derivative parts of q pass through the sensor unchanged.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "scaratune/core/integer_range.h"
#include "scaratune/core/scalar.h"

namespace scaratune {

enum class VelocitySource { kMeasured, kDifference };
const char* ToString(VelocitySource source);
bool FromString(const std::string& name, VelocitySource* source);

inline constexpr IntegerRange kSensorDelayRange{0, 100000L};  // samples

struct SensorOptions {
  std::array<double, 2> noise_std{0.0, 0.0};           // rad, per joint, ≥ 0
  std::array<double, 2> velocity_noise_std{0.0, 0.0};  // rad/s, per joint, ≥ 0
  std::array<double, 2> resolution{0.0, 0.0};          // rad, encoder step; 0 = none
  VelocitySource velocity = VelocitySource::kMeasured;
  int delay = 0;           // samples, ≥ 0
  std::uint64_t seed = 0;  // noise stream
  // Further keys of the noise stream, set by the spec reader (the scenario's
  // position) and the uncertainty sample set (the sample); not read from files.
  std::uint64_t scenario_index = 0;
  std::uint64_t sample_index = 0;

  // `field` (if given) names the failing member ("noise_std/1", "delay");
  // *error as ActuatorOptions::IsValid's.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
inline std::uint64_t SplitMix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A 64-bit hash of a tuple of counters: each counter is absorbed by one
// SplitMix64 round (so (a, b) and (b, a) differ).
inline std::uint64_t CounterHash(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0,
                                 std::uint64_t d = 0) {
  std::uint64_t h = SplitMix64(seed);
  h = SplitMix64(h ^ a);
  h = SplitMix64(h ^ b);
  h = SplitMix64(h ^ c);
  return SplitMix64(h ^ d);
}

// Uniform in the open interval (0, 1): the top 53 bits, centred in their cell.
inline double UnitFromHash(std::uint64_t h) { return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53; }

// Standard normal from two independent hashes (Box–Muller).
inline double NormalFromHashes(std::uint64_t h1, std::uint64_t h2) {
  const double u1 = UnitFromHash(h1), u2 = UnitFromHash(h2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.141592653589793 * u2);
}

template <typename T>
class Sensor {
 public:
  Sensor(const SensorOptions& options, double sample_time)
      : options_(options), sample_time_(sample_time), readings_(static_cast<std::size_t>(options.delay) + 1) {}

  // What the controller sees at sample instant k (k = 0, 1, ... in order) of true state x.
  Vec4<T> Measure(long k, const Vec4<T>& x) {
    Vec4<T> m = x;
    for (int j = 0; j < 2; ++j) {
      if (options_.noise_std[j] > 0.0) m(j) += options_.noise_std[j] * Normal(k, j);
      const double r = options_.resolution[j];
      if (r > 0.0) {
        const double v = Value(m(j));
        m(j) += r * std::round(v / r) - v;
      }
    }
    for (int j = 0; j < 2; ++j) {
      if (options_.velocity == VelocitySource::kDifference) {
        m(2 + j) = k == 0 ? T(0.0) : (m(j) - last_q_(j)) / sample_time_;
      }
      if (options_.velocity_noise_std[j] > 0.0) m(2 + j) += options_.velocity_noise_std[j] * Normal(k, 2 + j);
    }
    last_q_ = m.template head<2>();
    if (options_.delay == 0) return m;
    const std::size_t n = readings_.size();
    readings_[static_cast<std::size_t>(k) % n] = m;
    if (k == 0) first_ = m;
    return k < options_.delay ? first_ : readings_[static_cast<std::size_t>(k - options_.delay) % n];
  }

 private:
  double Normal(long k, int channel) const {
    const std::uint64_t base = CounterHash(options_.seed, options_.sample_index, options_.scenario_index,
                                           static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(channel));
    return NormalFromHashes(SplitMix64(base), SplitMix64(base ^ 0x5bd1e9955bd1e995ULL));
  }

  SensorOptions options_;
  double sample_time_;
  std::vector<Vec4<T>> readings_;  // ring buffer of the last delay + 1 readings
  Vec4<T> first_ = Vec4<T>::Zero();
  Vec2<T> last_q_ = Vec2<T>::Zero();
};

}  // namespace scaratune
