// Sensor realism (sensor.h) and its reader: the counter-based noise generator
// against the standard normal's moments, the sensor's readings against their
// definitions, a zero sensor bit for bit the run without one, quantisation's
// bound on a settled error, and the sensor block's located errors.
#include "scaratune/model/sensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <nlohmann/json.hpp>

#include "scaratune/simulation/simulator.h"
#include "scaratune/study/spec.h"

namespace scaratune {
namespace sensor_test {

using nlohmann::json;

TEST(CounterNoise, StandardNormalMomentsAndIndependentKeys) {
  // n = 200000 draws: the sample mean has sd 1/sqrt(n) = 0.0022, the sample
  // variance sd sqrt(2/n) = 0.0032, a lag-1 correlation sd 1/sqrt(n); 5 sd bounds.
  const int n = 200000;
  double sum = 0.0, sq = 0.0, cross = 0.0, prev = 0.0, fourth = 0.0;
  for (int k = 0; k < n; ++k) {
    const std::uint64_t h = CounterHash(7, 0, 1, static_cast<std::uint64_t>(k), 0);
    const double z = NormalFromHashes(SplitMix64(h), SplitMix64(h ^ 0x5bd1e9955bd1e995ULL));
    sum += z;
    sq += z * z;
    fourth += z * z * z * z;
    if (k > 0) cross += z * prev;
    prev = z;
  }
  EXPECT_NEAR(sum / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(sq / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(fourth / n, 3.0, 5.0 * std::sqrt(96.0 / n));  // E z^4 = 3, Var z^4 = 96
  EXPECT_NEAR(cross / n, 0.0, 5.0 / std::sqrt(n));
  // Each key component changes the draw.
  const std::uint64_t base = CounterHash(7, 3, 1, 10, 0);
  EXPECT_NE(base, CounterHash(8, 3, 1, 10, 0));
  EXPECT_NE(base, CounterHash(7, 4, 1, 10, 0));
  EXPECT_NE(base, CounterHash(7, 3, 2, 10, 0));
  EXPECT_NE(base, CounterHash(7, 3, 1, 11, 0));
  EXPECT_NE(base, CounterHash(7, 3, 1, 10, 1));
  EXPECT_NE(CounterHash(7, 1, 2), CounterHash(7, 2, 1));
}

// data/regression/stochastic/streams.json: the generator's outputs for fixed
// counters, computed independently of this code by tests/stochastic_goldens.py
// (which ctest stochastic_goldens.check runs against the same file). Its first
// entry, SplitMix64 of 0, is 0xe220a8397b1dcdaf, the first output of Vigna's
// reference splitmix64.c seeded with 0.
json StreamGoldens() {
  std::ifstream in(std::string(SCARATUNE_SOURCE_DIR) + "/data/regression/stochastic/streams.json");
  return json::parse(in);
}

std::uint64_t U64(const json& decimal) { return std::stoull(decimal.get<std::string>()); }

TEST(CounterNoise, HashesAndNormalsEqualTheIndependentGoldens) {
  const json g = StreamGoldens();
  const double rtol = g["tolerance"]["rtol"].get<double>();
  EXPECT_EQ(SplitMix64(0), 0xe220a8397b1dcdafULL);
  for (const json& c : g["splitmix64"]) EXPECT_EQ(SplitMix64(U64(c["input"])), U64(c["output"])) << c.dump();
  const std::uint64_t seed = g["counter_hash"]["seed"].get<std::uint64_t>();
  for (const json& c : g["counter_hash"]["cases"]) {
    const std::vector<std::uint64_t> k = c["counters"].get<std::vector<std::uint64_t>>();
    const std::uint64_t h = CounterHash(seed, k[0], k[1], k[2], k[3]);
    EXPECT_EQ(h, U64(c["hash"])) << c.dump();
    EXPECT_EQ(UnitFromHash(h), c["unit"].get<double>()) << c.dump();
    const double z = c["normal"].get<double>();
    EXPECT_NEAR(NormalFromHashes(h, SplitMix64(h)), z, rtol * std::abs(z)) << c.dump();
  }
}

// The sensor's stream through Measure: unit standard deviations on every
// channel, no quantisation, measured velocity, a state of zeros, so the
// reading of instant k is (n(k, 0), n(k, 1), n(k, 2), n(k, 3)).
TEST(SensorReadings, NoiseStreamEqualsTheIndependentGoldens) {
  const json g = StreamGoldens()["sensor_noise"];
  SensorOptions o;
  o.noise_std = {1.0, 1.0};
  o.velocity_noise_std = {1.0, 1.0};
  o.seed = g["seed"].get<std::uint64_t>();
  o.sample_index = g["sample_index"].get<std::uint64_t>();
  o.scenario_index = g["scenario_index"].get<std::uint64_t>();
  Sensor<double> sensor(o, 1e-3);
  const std::vector<std::vector<double>> expected = g["values"].get<std::vector<std::vector<double>>>();
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const Vec4<double> m = sensor.Measure(static_cast<long>(k), Vec4<double>::Zero());
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(m(c), expected[k][c], 1e-14 * std::abs(expected[k][c])) << k << ", " << c;
  }
}

TEST(SensorReadings, DifferenceVelocityQuantisationAndDelayFollowTheirDefinitions) {
  SensorOptions o;
  o.resolution = {0.25, 0.5};
  o.velocity = VelocitySource::kDifference;
  o.delay = 2;
  const double ts = 0.1;
  Sensor<double> sensor(o, ts);
  std::vector<Vec4<double>> seen;
  const double q1[] = {0.1, 0.2, 0.4, 0.9, 1.3};
  for (int k = 0; k < 5; ++k) {
    Vec4<double> x(q1[k], -q1[k], 5.0, 6.0);
    seen.push_back(sensor.Measure(k, x));
  }
  // Readings without delay: Q(q) and the backward difference of Q(q).
  auto quant = [](double v, double r) { return r * std::round(v / r); };
  std::vector<Vec4<double>> reading;
  for (int k = 0; k < 5; ++k) {
    const double a = quant(q1[k], 0.25), b = quant(-q1[k], 0.5);
    const double da = k == 0 ? 0.0 : (a - quant(q1[k - 1], 0.25)) / ts;
    const double db = k == 0 ? 0.0 : (b - quant(-q1[k - 1], 0.5)) / ts;
    reading.emplace_back(a, b, da, db);
  }
  EXPECT_EQ(seen[0], reading[0]);
  EXPECT_EQ(seen[1], reading[0]);  // before `delay` instants: the first reading
  for (int k = 2; k < 5; ++k) EXPECT_EQ(seen[k], reading[k - 2]) << "k = " << k;
}

TEST(SensorReadings, NoiseHasTheGivenStandardDeviationAndDependsOnEveryKey) {
  SensorOptions o;
  o.noise_std = {1e-3, 0.0};
  o.velocity_noise_std = {0.0, 2.0};
  o.seed = 11;
  const int n = 20000;
  Sensor<double> sensor(o, 1e-3);
  double sq_q1 = 0.0, sq_dq2 = 0.0;
  const Vec4<double> x(0.5, 0.25, 1.0, -1.0);
  for (int k = 0; k < n; ++k) {
    const Vec4<double> m = sensor.Measure(k, x);
    EXPECT_EQ(m(1), x(1));
    EXPECT_EQ(m(2), x(2));
    sq_q1 += (m(0) - x(0)) * (m(0) - x(0));
    sq_dq2 += (m(3) - x(3)) * (m(3) - x(3));
  }
  EXPECT_NEAR(std::sqrt(sq_q1 / n) / 1e-3, 1.0, 5.0 * std::sqrt(0.5 / n));
  EXPECT_NEAR(std::sqrt(sq_dq2 / n) / 2.0, 1.0, 5.0 * std::sqrt(0.5 / n));
  const auto first = [&](SensorOptions v) { return Sensor<double>(v, 1e-3).Measure(0, x)(0); };
  const double base = first(o);
  SensorOptions other = o;
  other.seed = 12;
  EXPECT_NE(first(other), base);
  other = o;
  other.sample_index = 1;
  EXPECT_NE(first(other), base);
  other = o;
  other.scenario_index = 1;
  EXPECT_NE(first(other), base);
  EXPECT_EQ(first(o), base);
}

// Backstepping with moderate gains (poles −20, −50 rad/s) under a 1 ms hold.
ControllerParams<double> ModerateBackstepping() {
  ControllerParams<double> c;
  c.type = ControllerType::kBackstepping;
  c.backstepping.k1 << 20.0, 20.0;
  c.backstepping.k2 << 50.0, 50.0;
  return c;
}

SimulationOptions Options(double duration) {
  SimulationOptions o;
  o.duration = duration;
  o.integrator.rtol = 1e-10;
  o.integrator.atol = 1e-12;
  return o;
}

TEST(SensorInLoop, ZeroSensorIsBitForBitTheRunWithout) {
  ScenarioOptions plain;
  plain.actuator.sample_time = 1e-3;
  ScenarioOptions zero = plain;
  zero.sensor = SensorOptions{};
  zero.sensor->seed = 99;
  zero.sensor->sample_index = 5;
  for (ControllerType type : {ControllerType::kBackstepping, ControllerType::kHybrid}) {
    ControllerParams<double> c = ModerateBackstepping();
    c.type = type;
    c.pch.KP << 2.0, 2.0;
    c.pch.KD << 0.5, 0.5;
    c.pch.a << 0.07, 0.03, 0.03;
    const SimulationResult<double> a = Simulate<double>(ModelType::kPaper, c, plain, Options(0.3));
    const SimulationResult<double> b = Simulate<double>(ModelType::kPaper, c, zero, Options(0.3));
    ASSERT_EQ(a.status, SolverStatus::kOk);
    ASSERT_EQ(a.solution.segments.size(), b.solution.segments.size());
    for (std::size_t i = 0; i < a.solution.segments.size(); ++i) {
      const auto& sa = a.solution.segments[i];
      const auto& sb = b.solution.segments[i];
      ASSERT_EQ(sa.t_end, sb.t_end);
      ASSERT_EQ(sa.Evaluate(sa.t_end), sb.Evaluate(sb.t_end)) << "segment " << i;
    }
    for (std::size_t m = 0; m < a.modes.size(); ++m) ASSERT_EQ(a.modes[m].held_tau, b.modes[m].held_tau);
  }
}

TEST(SensorInLoop, QuantisationMovesTheSettledErrorByAtMostHalfAStep) {
  // Target on the encoder grid: once Q(q) = qd the law is pure damping, so q
  // comes to rest inside qd's cell, |q − qd| ≤ r/2 (plus the loop's own error).
  const double r = 2.0 * 3.141592653589793 / 131072.0;  // 17-bit encoder
  ScenarioOptions s;
  s.actuator.sample_time = 1e-3;
  s.reference.target = {8000 * r, 6000 * r};
  const ControllerParams<double> c = ModerateBackstepping();
  const SimulationResult<double> exact = Simulate<double>(ModelType::kPaper, c, s, Options(2.0));
  s.sensor = SensorOptions{};
  s.sensor->resolution = {r, r};
  const SimulationResult<double> quantised = Simulate<double>(ModelType::kPaper, c, s, Options(2.0));
  ASSERT_EQ(exact.status, SolverStatus::kOk);
  ASSERT_EQ(quantised.status, SolverStatus::kOk);
  const Vec4<double> xe = exact.solution.Evaluate(2.0), xq = quantised.solution.Evaluate(2.0);
  for (int j = 0; j < 2; ++j) {
    const double e0 = std::abs(xe(j) - s.reference.target[j]);
    const double eq = std::abs(xq(j) - s.reference.target[j]);
    EXPECT_LE(eq, 0.5 * r + e0) << "joint " << j + 1;
    EXPECT_GT(eq, e0) << "joint " << j + 1 << ": the quantiser had no effect";
  }
}

json SampledStudy() {
  return json::parse(R"({
    "scenarios": [{"name": "s", "reference": {"type": "step"}, "sample_time": 0.001,
                   "sensor": {"noise_std": [1e-5, 1e-5], "resolution": [4.8e-5, 4.8e-5],
                              "velocity": "difference", "delay": 1, "seed": 3}}],
    "controllers": [{"type": "hybrid"}]})");
}

TEST(SensorSpec, ReadsEveryFieldAndWritesThemBack) {
  const Study study = ParseStudy(SampledStudy(), "s.json");
  ASSERT_TRUE(study.scenarios[0].sensor);
  const SensorOptions& o = *study.scenarios[0].sensor;
  EXPECT_EQ(o.noise_std[1], 1e-5);
  EXPECT_EQ(o.resolution[0], 4.8e-5);
  EXPECT_EQ(o.velocity, VelocitySource::kDifference);
  EXPECT_EQ(o.delay, 1);
  EXPECT_EQ(o.seed, 3u);
  const json resolved = ResolvedJson(study);
  EXPECT_EQ(resolved["scenarios"][0]["sensor"]["velocity_noise_std"], json::array({0.0, 0.0}));
  const Study again = ParseStudy(resolved, "s.json");
  EXPECT_EQ(again.scenarios[0].sensor->resolution, o.resolution);
  EXPECT_EQ(ResolvedJson(again), resolved);
}

void ExpectErrorAt(const json& doc, const std::string& pointer) {
  try {
    ParseStudy(doc, "s.json");
    ADD_FAILURE() << "accepted " << doc.dump();
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), pointer) << e.what();
    EXPECT_NE(std::string(e.what()).find("s.json"), std::string::npos);
  }
}

TEST(SensorSpec, BadFieldsNameTheirPointer) {
  const std::string p = "/scenarios/0/sensor";
  json doc = SampledStudy();
  doc["scenarios"][0].erase("sample_time");
  ExpectErrorAt(doc, p);
  doc = SampledStudy();
  doc["scenarios"][0]["sensor"]["noise_std"] = {-1e-5, 0};
  ExpectErrorAt(doc, p + "/noise_std/0");
  doc = SampledStudy();
  doc["scenarios"][0]["sensor"]["resolution"] = {0, -1};
  ExpectErrorAt(doc, p + "/resolution/1");
  doc = SampledStudy();
  doc["scenarios"][0]["sensor"]["velocity"] = "estimated";
  ExpectErrorAt(doc, p + "/velocity");
  doc = SampledStudy();
  doc["scenarios"][0]["sensor"]["delay"] = 1.5;
  ExpectErrorAt(doc, p + "/delay");
  doc = SampledStudy();
  doc["scenarios"][0]["sensor"]["bias"] = 1;
  ExpectErrorAt(doc, p + "/bias");
}

}  // namespace sensor_test
}  // namespace scaratune
