// Uncertainty sampling (distributions.h, uncertainty.h) and the uncertainty
// block's reader: the normal quantile against tabulated values, Sobol' points
// against SciPy's, the stratification LHS and Sobol' guarantee, truncation,
// samples written at their pointers, and the block's located errors.
#include "scaratune/uncertainty/uncertainty.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <string>
#include <nlohmann/json.hpp>
#include <set>

#include "scaratune/study/distributions.h"

namespace scaratune {
namespace uncertainty_test {

using nlohmann::json;

TEST(Distributions, NormalQuantileMatchesTabulatedValues) {
  // Φ⁻¹ at 0.5, 0.95, 0.975, 0.995, 1e-10 (Abramowitz & Stegun Table 26.5 / standard tables).
  EXPECT_EQ(NormalQuantile(0.5), 0.0);
  EXPECT_NEAR(NormalQuantile(0.95), 1.6448536269514722, 1e-14);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-14);
  EXPECT_NEAR(NormalQuantile(0.005), -2.5758293035489004, 1e-14);
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-12);
  for (double p : {1e-12, 0.001, 0.02425, 0.3, 0.7, 0.97575, 0.999, 1 - 1e-9}) {
    const double x = NormalQuantile(p);
    EXPECT_NEAR(p < 0.5 ? NormalCdf(x) / p : (1 - NormalCdf(x)) / (1 - p), 1.0, 1e-12) << p;
  }
}

TEST(Distributions, TruncatedNormalStaysInsideAndHasTheConditionedQuantiles) {
  UncertainParameter p;
  p.distribution = Distribution::kNormal;
  p.a = 1.0;
  p.b = 0.2;
  p.lower = 0.9;
  p.upper = 1.5;
  // Conditioned on [0.9, 1.5]: median at Φ⁻¹((Φ(−0.5) + Φ(2.5))/2).
  const double lo = NormalCdf(-0.5), hi = NormalCdf(2.5);
  EXPECT_NEAR(ParameterValue(p, 0.5), 1.0 + 0.2 * NormalQuantile(0.5 * (lo + hi)), 1e-14);
  EXPECT_NEAR(ParameterValue(p, 1e-12), 0.9, 1e-9);
  EXPECT_NEAR(ParameterValue(p, 1 - 1e-12), 1.5, 1e-9);
  for (double u = 0.001; u < 1; u += 0.01) {
    const double v = ParameterValue(p, u);
    EXPECT_GE(v, 0.9);
    EXPECT_LE(v, 1.5);
  }
  UncertainParameter ln;
  ln.distribution = Distribution::kLognormal;
  ln.a = std::log(2.0);
  ln.b = 0.5;
  EXPECT_NEAR(ParameterValue(ln, 0.5), 2.0, 1e-14);  // the median is exp(mu)
  EXPECT_NEAR(ParameterValue(ln, 0.975), 2.0 * std::exp(0.5 * 1.959963984540054), 1e-12);
}

TEST(Sampling, SobolPointsMatchSciPy) {
  // scipy 1.10.1: qmc.Sobol(d=33, scramble=False, bits=32); fast_forward(i);
  // round(random(1)[0][[0, 1, 2, 9, 20, 32]] * 2**32). SciPy generates in
  // Antonov–Saleev (Gray code) order: its point i is ours at index i ^ (i >> 1).
  const std::size_t dims[] = {0, 1, 2, 9, 20, 32};
  const std::uint64_t index[] = {1000, 4095, 54321, 123457};
  const std::uint32_t expected[4][6] = {
      {943718400u, 415236096u, 2227175424u, 297795584u, 2243952640u, 1270874112u},
      {1048576u, 4042260480u, 1435500544u, 1058013184u, 969932800u, 3266314240u},
      {2491219968u, 2536177664u, 3146842112u, 2119237632u, 2174681088u, 3956998144u},
      {2261286912u, 2932375552u, 3467149312u, 3217195008u, 2654699520u, 3277488128u}};
  for (int i = 0; i < 4; ++i) {
    for (int d = 0; d < 6; ++d) EXPECT_EQ(SobolInteger(index[i] ^ (index[i] >> 1), dims[d]), expected[i][d]) << index[i] << ", " << dims[d];
  }
}

// data/regression/stochastic/streams.json (tests/stochastic_goldens.py, which
// computes it without this code and checks it in ctest stochastic_goldens.check):
// the Sobol' direction numbers v_1..v_32 of all 33 dimensions, expanded from
// Joe & Kuo's table as SciPy ships it, and one plan of each sampling method.
json StreamGoldens() {
  std::ifstream in(std::string(SCARATUNE_SOURCE_DIR) + "/data/regression/stochastic/streams.json");
  return json::parse(in);
}

TEST(Sampling, SobolDirectionNumbersAreJoeKuos) {
  const json g = StreamGoldens()["sobol_directions"];
  ASSERT_EQ(g.size(), kSobolMaxDimensions);
  for (std::size_t dim = 0; dim < g.size(); ++dim) {
    for (int k = 0; k < 32; ++k) {
      // Point 2^k of the sequence is the direction number v_{k+1} itself.
      EXPECT_EQ(SobolInteger(std::uint64_t{1} << k, dim), std::stoull(g[dim][k].get<std::string>()))
          << "dimension " << dim << ", v_" << k + 1;
    }
  }
}

TEST(Sampling, PlansEqualTheIndependentGoldens) {
  const json g = StreamGoldens()["plans"];
  const long n = g["samples"].get<long>();
  const std::size_t d = g["dimensions"].get<std::size_t>();
  const std::uint64_t seed = g["seed"].get<std::uint64_t>();
  for (const auto& [name, sampling] : {std::pair<const char*, Sampling>{"random", Sampling::kRandom},
                                       {"lhs", Sampling::kLhs}, {"sobol", Sampling::kSobol}}) {
    const std::vector<std::vector<double>> expected = g[name].get<std::vector<std::vector<double>>>();
    EXPECT_EQ(UnitSamples(sampling, n, d, seed), expected) << name;  // exact: integer arithmetic and one rounding
  }
}

TEST(Sampling, LhsAndSobolPutOnePointInEveryStratumRandomDoesNot) {
  const long n = 64;
  for (Sampling s : {Sampling::kLhs, Sampling::kSobol, Sampling::kRandom}) {
    const auto u = UnitSamples(s, n, 5, 17);
    bool all_stratified = true;
    for (std::size_t k = 0; k < 5; ++k) {
      std::set<long> cells;
      for (long i = 0; i < n; ++i) {
        ASSERT_GT(u[i][k], 0.0);
        ASSERT_LT(u[i][k], 1.0);
        cells.insert(static_cast<long>(std::floor(u[i][k] * n)));
      }
      all_stratified = all_stratified && static_cast<long>(cells.size()) == n;
    }
    // 64 uniform draws fill all 64 cells with probability 64!/64^64 ≈ 1e-27.
    EXPECT_EQ(all_stratified, s != Sampling::kRandom) << ToString(s);
  }
  // The seed changes the plan; the same seed repeats it.
  EXPECT_EQ(UnitSamples(Sampling::kLhs, n, 3, 1), UnitSamples(Sampling::kLhs, n, 3, 1));
  EXPECT_NE(UnitSamples(Sampling::kLhs, n, 3, 1), UnitSamples(Sampling::kLhs, n, 3, 2));
  EXPECT_NE(UnitSamples(Sampling::kSobol, n, 3, 1), UnitSamples(Sampling::kSobol, n, 3, 2));
}

json UncertainStudy() {
  return json::parse(R"({
    "plant": {"inertia_scale": 1.0},
    "scenarios": [{"name": "a", "reference": {"type": "step"}, "sample_time": 0.001,
                   "sensor": {"noise_std": [1e-5, 1e-5]}},
                  {"name": "b", "reference": {"type": "step"},
                   "disturbances": [{"joint": 1, "start": 0.5, "torque": 1.0}]}],
    "controllers": [{"type": "hybrid"}],
    "uncertainty": {"samples": 8, "sampling": "lhs", "seed": 4, "parameters": [
      {"path": "/plant/inertia_scale", "distribution": "uniform", "min": 0.8, "max": 1.2},
      {"path": "/scenarios/1/plant/viscous_friction/0", "distribution": "normal", "mean": 0.01, "std": 0.002,
       "lower": 0.0},
      {"path": "/scenarios/1/disturbances/0/torque", "distribution": "lognormal", "mu": 0.0, "sigma": 0.3},
      {"path": "/scenarios/0/sensor/noise_std/1", "distribution": "uniform", "min": 0.0, "max": 1e-4}]}})");
}

TEST(SampleSetTest, EverySampleIsTheStudyWithItsValuesWrittenAtTheirPointers) {
  const Study study = ParseStudy(UncertainStudy(), "u.json");
  ASSERT_TRUE(study.uncertainty);
  EXPECT_EQ(study.uncertainty->parameters[1].nominal, 0.0);  // the plant's friction (no override)
  const SampleSet set(study);
  ASSERT_EQ(set.size(), 8u);
  const json base = ResolvedJson(study);
  for (std::size_t i = 0; i < set.size(); ++i) {
    const std::vector<double>& v = set.values(i);
    const Study s = set.SampleStudy(i, base, "u.json");
    EXPECT_EQ(s.plant.inertia_scale, v[0]);
    EXPECT_EQ(s.scenarios[0].plant.inertia_scale, v[0]);  // a /plant pointer reaches every scenario
    EXPECT_EQ(s.scenarios[1].plant.inertia_scale, v[0]);
    EXPECT_EQ(s.scenarios[1].plant.viscous_friction[0], v[1]);
    EXPECT_EQ(s.scenarios[0].plant.viscous_friction[0], 0.0);
    EXPECT_EQ(s.scenarios[1].disturbances[0].torque, v[2]);
    EXPECT_EQ(s.scenarios[0].sensor->noise_std[1], v[3]);
    EXPECT_EQ(s.scenarios[0].sensor->sample_index, i);
    EXPECT_EQ(s.scenarios[0].sensor->scenario_index, 0u);
    EXPECT_GE(v[1], 0.0);
  }
  // The same seed gives the same samples.
  const SampleSet again(ParseStudy(UncertainStudy(), "u.json"));
  for (std::size_t i = 0; i < set.size(); ++i) EXPECT_EQ(again.values(i), set.values(i));
}

void ExpectErrorAt(const json& doc, const std::string& pointer, const std::string& says = "") {
  try {
    ParseStudy(doc, "u.json");
    ADD_FAILURE() << "accepted " << doc.dump();
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), pointer) << e.what();
    EXPECT_NE(std::string(e.what()).find("u.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
}

TEST(UncertaintySpec, BadFieldsNameTheirPointer) {
  const std::string p = "/uncertainty/parameters/";
  const auto with = [](const std::function<void(json&)>& edit) {
    json doc = UncertainStudy();
    edit(doc);
    return doc;
  };
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["distribution"] = "beta"; }), p + "0/distribution");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][1]["std"] = -0.1; }), p + "1/std");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][2]["sigma"] = -1; }), p + "2/sigma");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["max"] = 0.8; }), p + "0/max");
  ExpectErrorAt(with([](json& d) {
                  d["uncertainty"]["parameters"][1]["lower"] = 0.02;
                  d["uncertainty"]["parameters"][1]["upper"] = 0.02;
                }),
                p + "1/upper");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["path"] = "/controllers/0/T_C"; }), p + "0/path",
                "cannot be uncertain");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["path"] = "/simulation/duration"; }), p + "0/path");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["path"] = "/scenarios/0/name"; }), p + "0/path");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["path"] = "/scenarios/1/sensor/noise_std/0"; }),
                p + "0/path");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][3]["path"] = "/plant/inertia_scale"; }), p + "3/path",
                "twice");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0]["mean"] = 1; }), p + "0/mean");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"][0].erase("max"); }), p + "0/max");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["sampling"] = "halton"; }), "/uncertainty/sampling");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["samples"] = 0; }), "/uncertainty/samples");
  ExpectErrorAt(with([](json& d) { d["uncertainty"]["parameters"] = json::array(); }), "/uncertainty/parameters");
}

}  // namespace uncertainty_test
}  // namespace scaratune
