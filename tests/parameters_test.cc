// ParameterSpace (parameters.h): the unit-cube maps and writing tuned values
// back into study documents.
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/study/parameters.h"
#include "scaratune/study/spec.h"

namespace parameters_test {

using nlohmann::json;
using namespace scaratune;

ParameterOptions Param(double lower, double upper, ParameterScale scale, const std::string& path = "/x") {
  ParameterOptions p;
  p.path = path;
  p.lower = lower;
  p.upper = upper;
  p.scale = scale;
  p.initial = lower;
  return p;
}

// Spaces that cover the cases: linear across zero, linear far from zero, log
// over many decades, log over less than one.
ParameterSpace TestSpace() {
  return ParameterSpace({Param(-0.01, 0.01, ParameterScale::kLinear), Param(1e3, 1e7, ParameterScale::kLinear),
                         Param(0.01, 1e5, ParameterScale::kLog), Param(0.5, 2.0, ParameterScale::kLog)});
}

TEST(ParameterSpace, UnitMapsAreInverseOfEachOther) {
  const ParameterSpace space = TestSpace();
  for (std::size_t i = 0; i < space.size(); ++i) {
    SCOPED_TRACE(i);
    const ParameterOptions& p = space[i];
    for (int k = 0; k <= 1000; ++k) {
      const double u = k / 1000.0;
      const double v = space.ToValue(i, u);
      // u → value → u: a few roundings of O(1) quantities (the log map divides
      // two logarithms, each rounded to 1 ulp of at most |log(upper/lower)|).
      EXPECT_NEAR(space.ToUnit(i, v), u, 8 * std::numeric_limits<double>::epsilon());
      // value → u → value: rounding of the value, relative to the range of values.
      const double range = std::max(std::abs(p.lower), std::abs(p.upper));
      EXPECT_NEAR(space.ToValue(i, space.ToUnit(i, v)), v, 32 * std::numeric_limits<double>::epsilon() * range);
    }
  }
}

// The spec's point is where every optimizer starts: Values(Units(initial))
// must give the initial values bit for bit on both scales, although the
// plain maps do not invert each other exactly (checked first, so the test
// holds a case where they differ).
TEST(ParameterSpace, InitialPointRoundTripsBitForBit) {
  std::vector<ParameterOptions> params;
  for (double initial : {1000.0, 0.3, 200000.0, 7.0, 33.3}) {
    ParameterOptions log = Param(10.0, 1e7, ParameterScale::kLog);
    log.initial = initial < 10.0 ? initial * 10.0 : initial;
    params.push_back(log);
    ParameterOptions lin = Param(0.01, 3e5, ParameterScale::kLinear);
    lin.initial = initial;
    params.push_back(lin);
  }
  const ParameterSpace space(params);
  bool plain_maps_differ = false;
  for (std::size_t i = 0; i < space.size(); ++i) {
    plain_maps_differ = plain_maps_differ || space.ToValue(i, space.ToUnit(i, space[i].initial)) != space[i].initial;
  }
  ASSERT_TRUE(plain_maps_differ);  // e.g. 1000 on [10, 1e7] log comes back as 999.99999999999977
  const std::vector<double> initial = space.InitialValues();
  const std::vector<double> back = space.Values(space.Units(initial));
  ASSERT_EQ(back.size(), initial.size());
  for (std::size_t i = 0; i < initial.size(); ++i) {
    EXPECT_EQ(std::memcmp(&back[i], &initial[i], sizeof(double)), 0) << i << ": " << back[i] << " vs " << initial[i];
  }
}

TEST(ParameterSpace, EndsMapExactlyOntoTheBounds) {
  const ParameterSpace space = TestSpace();
  const std::vector<double> lo = space.Values({0.0, 0.0, 0.0, 0.0});
  const std::vector<double> hi = space.Values({1.0, 1.0, 1.0, 1.0});
  for (std::size_t i = 0; i < space.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(lo[i], space[i].lower);
    EXPECT_EQ(hi[i], space[i].upper);
    EXPECT_EQ(space.ToUnit(i, space[i].lower), 0.0);
    EXPECT_EQ(space.ToUnit(i, space[i].upper), 1.0);
  }
  // Outside the cube, the values stay on the bounds; outside the bounds, u stays in [0, 1].
  const std::vector<double> below = space.Values({-0.5, -1e-300, -2.0, -1.0});
  const std::vector<double> above = space.Values({1.5, 1.0 + 1e-15, 3.0, 2.0});
  for (std::size_t i = 0; i < space.size(); ++i) {
    EXPECT_EQ(below[i], space[i].lower);
    EXPECT_EQ(above[i], space[i].upper);
    EXPECT_EQ(space.ToUnit(i, space[i].upper + std::abs(space[i].upper)), 1.0);
    EXPECT_EQ(space.ToUnit(i, space[i].lower - 0.25 * std::abs(space[i].lower)), 0.0);
  }
}

TEST(ParameterSpace, MapsAreMonotone) {
  const ParameterSpace space = TestSpace();
  for (std::size_t i = 0; i < space.size(); ++i) {
    SCOPED_TRACE(i);
    double previous = -std::numeric_limits<double>::infinity();
    double previous_u = -1.0;
    for (int k = 0; k <= 4096; ++k) {
      const double v = space.Values(std::vector<double>(space.size(), k / 4096.0))[i];
      EXPECT_GT(v, previous) << "u = " << k / 4096.0;
      EXPECT_GE(v, space[i].lower);
      EXPECT_LE(v, space[i].upper);
      const double u = space.ToUnit(i, v);
      EXPECT_GT(u, previous_u);
      previous = v;
      previous_u = u;
    }
  }
}

// Identities of the two maps: the midpoint is the arithmetic mean (linear) or
// the geometric mean (log), and the derivative (through ceres::Jet) is
// upper − lower or value · ln(upper/lower).
TEST(ParameterSpace, MidpointsAndDerivativesFollowTheScale) {
  const ParameterSpace space = TestSpace();
  using Jet = ceres::Jet<double, 1>;
  for (std::size_t i = 0; i < space.size(); ++i) {
    SCOPED_TRACE(i);
    const ParameterOptions& p = space[i];
    const bool log = p.scale == ParameterScale::kLog;
    const double mid = log ? std::sqrt(p.lower * p.upper) : 0.5 * (p.lower + p.upper);
    // Rounding of a few operations on numbers of the size of the bounds.
    EXPECT_NEAR(space.ToValue(i, 0.5), mid, 8 * std::numeric_limits<double>::epsilon() * std::max(std::abs(p.upper), std::abs(p.lower)));
    for (double u : {0.1, 0.5, 0.9}) {
      const Jet v = space.ToValue(i, Jet(u, 0));
      EXPECT_EQ(v.a, space.ToValue(i, u));
      const double expected = log ? v.a * std::log(p.upper / p.lower) : p.upper - p.lower;
      EXPECT_NEAR(v.v[0], expected, 8 * std::numeric_limits<double>::epsilon() * std::abs(expected));  // rounding only
    }
  }
}

// ---------------------------------------------------------------------------
// Documents

const char* kHybridSource = R"({
  "name": "write_into",
  "simulation": {"duration": 0.1, "output_step": 0.01},
  "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
  "controllers": [{"type": "hybrid"}],
  "tuning": {
    "parameters": [{"path": "/controllers/0/pch/KP/0", "lower": 1000, "upper": 1e6, "scale": "log"}],
    "objective": [{"metric": "ise", "joint": "sum"}]
  }
})";

TEST(ParameterSpace, SpecParametersCarryTheirInitialValuesAndScale) {
  const Study study = ParseStudy(json::parse(kHybridSource), "write_into.json");
  ASSERT_TRUE(study.tuning.has_value());
  const ParameterSpace space(study.tuning->parameters);
  ASSERT_EQ(space.size(), 1u);
  EXPECT_EQ(space[0].scale, ParameterScale::kLog);
  EXPECT_EQ(space.InitialValues(), std::vector<double>{200000.0});  // the paper's K_P_PCH1 (model-and-laws.md)
  EXPECT_EQ(space.ValuesJson({12345.0}), json({{"/controllers/0/pch/KP/0", 12345.0}}));
}

TEST(ParameterSpace, ApplyWritesEveryPointerOfTheResolvedDocument) {
  const Study study = ParseStudy(json::parse(kHybridSource), "write_into.json");
  json resolved = ResolvedJson(study);
  const ParameterSpace space({Param(1, 1e6, ParameterScale::kLog, "/controllers/0/pch/KP/1"),
                              Param(0.01, 1, ParameterScale::kLog, "/controllers/0/T_C")});
  space.Apply({4321.0, 0.25}, &resolved);
  const Study out = ParseStudy(resolved, "applied.json");
  EXPECT_EQ(out.controllers[0].params.pch.KP(1), 4321.0);
  EXPECT_EQ(out.controllers[0].params.pch.KP(0), 200000.0);  // untouched default
  EXPECT_EQ(out.controllers[0].params.T_C, 0.25);
}

// The source left "pch" to defaults: WriteInto must create it, whole, so that
// the other K_P entry keeps the paper's 20000 and the document still parses.
TEST(ParameterSpace, WriteIntoCreatesContainersTheSourceLeftToDefaults) {
  const Study study = ParseStudy(json::parse(kHybridSource), "write_into.json");
  const ParameterSpace space(study.tuning->parameters);
  const json out = space.WriteInto(study.source, ResolvedJson(study), {5000.0});

  ASSERT_TRUE(out["controllers"][0].contains("pch")) << out.dump();
  EXPECT_EQ(out["controllers"][0]["pch"]["KP"], json({5000.0, 20000.0}));
  // Nothing else of the source changed.
  json rest = out;
  rest["controllers"][0].erase("pch");
  EXPECT_EQ(rest, study.source);

  const Study back = ParseStudy(out, "best_spec.json");
  const ControllerParams<double>& c = back.controllers[0].params;
  const ControllerParams<double> defaults;  // the paper's gains
  EXPECT_EQ(c.pch.KP(0), 5000.0);
  EXPECT_EQ(c.pch.KP(1), 20000.0);
  EXPECT_EQ(c.pch.KD, defaults.pch.KD);
  EXPECT_EQ(c.pch.a, defaults.pch.a);
  EXPECT_EQ(c.backstepping.k1, defaults.backstepping.k1);
  EXPECT_EQ(c.T_C, defaults.T_C);
  // The tuning block still reads, now starting from the written value.
  ASSERT_TRUE(back.tuning.has_value());
  EXPECT_EQ(back.tuning->parameters[0].initial, 5000.0);
}

// A partly given container keeps what the source gave; null counts as missing.
TEST(ParameterSpace, WriteIntoKeepsWhatTheSourceGave) {
  json source = json::parse(kHybridSource);
  source["controllers"][0]["pch"] = {{"KD", {5.0, 2.0}}};
  source["controllers"][0]["backstepping"] = nullptr;
  source["tuning"]["parameters"] = json::array(
      {{{"path", "/controllers/0/pch/KP/1"}, {"lower", 10}, {"upper", 1e6}, {"scale", "log"}},
       {{"path", "/controllers/0/backstepping/k2/0"}, {"lower", 10}, {"upper", 1e6}, {"scale", "log"}},
       {{"path", "/plant/inertia_scale"}, {"lower", 0.5}, {"upper", 2}}});
  const Study study = ParseStudy(source, "partial.json");
  const ParameterSpace space(study.tuning->parameters);
  const json out = space.WriteInto(study.source, ResolvedJson(study), {777.0, 888.0, 1.25});

  EXPECT_EQ(out["controllers"][0]["pch"]["KD"], json({5.0, 2.0}));
  EXPECT_EQ(out["controllers"][0]["pch"]["KP"], json({200000.0, 777.0}));
  EXPECT_EQ(out["controllers"][0]["backstepping"]["k2"], json({888.0, 200000.0}));
  EXPECT_EQ(out["plant"]["inertia_scale"], 1.25);

  const Study back = ParseStudy(out, "partial_best.json");
  const ControllerParams<double>& c = back.controllers[0].params;
  EXPECT_EQ(c.pch.KD(0), 5.0);
  EXPECT_EQ(c.pch.KD(1), 2.0);
  EXPECT_EQ(c.pch.KP(0), 200000.0);
  EXPECT_EQ(c.pch.KP(1), 777.0);
  EXPECT_EQ(c.backstepping.k2(0), 888.0);
  EXPECT_EQ(c.backstepping.k2(1), 200000.0);
  EXPECT_EQ(c.backstepping.k1(0), 1000.0);
  EXPECT_EQ(back.plant.inertia_scale, 1.25);
  EXPECT_EQ(back.scenarios[0].plant.inertia_scale, 1.25);  // scenarios inherit the study plant
}

}  // namespace parameters_test
