// Study files (spec.h): defaults, strict validation with located errors, round trips.
// Expected defaults are the paper's values (docs/explanation/model-and-laws.md).
#include "scaratune/study/spec.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/search/study_check.h"
#include "test_util.h"

namespace scaratune {
namespace spec_test {

using nlohmann::json;

constexpr const char* kFile = "studies/under_test.json";

// The smallest valid study: one step scenario, one hybrid controller.
json Minimal() {
  return json::parse(R"({
    "scenarios": [{"name": "s", "reference": {"type": "step"}}],
    "controllers": [{"type": "hybrid"}]
  })");
}

// Parses `doc` expecting a SpecError at `pointer` whose message names the
// file, the pointer and `shown` (the offending value or key as written).
::testing::AssertionResult FailsAt(const json& doc, const std::string& pointer, const std::string& shown) {
  try {
    ParseSearchableStudy(doc, kFile);  // the reader's rules and the backends' (study_check.h)
  } catch (const SpecError& e) {
    const std::string what = e.what();
    if (e.pointer() != pointer) {
      return ::testing::AssertionFailure()
             << "pointer() is \"" << e.pointer() << "\", expected \"" << pointer << "\"; what(): " << what;
    }
    if (e.file() != kFile) return ::testing::AssertionFailure() << "file() is \"" << e.file() << "\"";
    for (const std::string& part : {std::string(kFile), pointer, shown}) {
      if (what.find(part) == std::string::npos) {
        return ::testing::AssertionFailure() << "what() lacks \"" << part << "\": " << what;
      }
    }
    return ::testing::AssertionSuccess() << what;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-SpecError: " << e.what();
  }
  return ::testing::AssertionFailure() << "no error for " << doc.dump();
}

// A modification of the minimal study.
json With(const std::function<void(json&)>& edit) {
  json doc = Minimal();
  edit(doc);
  return doc;
}

json& Scenario(json& doc) { return doc["scenarios"][0]; }
json& Controller(json& doc) { return doc["controllers"][0]; }

json OneDisturbance(json d) { return json::array({d}); }

// ---------------------------------------------------------------------------
// Defaults.

TEST(SpecDefaults, HybridControllerHasPaperGains) {
  const Study s = ParseStudy(Minimal(), kFile);
  ASSERT_EQ(s.controllers.size(), 1u);
  const ControllerSpec& c = s.controllers[0];
  EXPECT_EQ(c.name, "hybrid");  // a controller without a name is named after its type
  const ControllerParams<double>& p = c.params;
  EXPECT_EQ(p.type, ControllerType::kHybrid);
  // The paper's PCH gains (model-and-laws.md): K_P = (200000, 20000), K_D = (10000, 1), a = (0.05, 1e-4, 1e-4).
  EXPECT_EQ(p.pch.KP(0), 200000.0);
  EXPECT_EQ(p.pch.KP(1), 20000.0);
  EXPECT_EQ(p.pch.KD(0), 10000.0);
  EXPECT_EQ(p.pch.KD(1), 1.0);
  EXPECT_EQ(p.pch.a(0), 0.05);
  EXPECT_EQ(p.pch.a(1), 1e-4);
  EXPECT_EQ(p.pch.a(2), 1e-4);
  // "Backstepping controller": k1 = 1000, k2 = 200000 for both joints.
  EXPECT_EQ(p.backstepping.k1(0), 1000.0);
  EXPECT_EQ(p.backstepping.k1(1), 1000.0);
  EXPECT_EQ(p.backstepping.k2(0), 200000.0);
  EXPECT_EQ(p.backstepping.k2(1), 200000.0);
  // "Hybrid law": T_C = 0.3 s, t1 = 1e-4 s, no β.
  EXPECT_EQ(p.T_C, 0.3);
  EXPECT_EQ(p.t1, 1e-4);
  EXPECT_FALSE(p.beta.has_value());
}

TEST(SpecDefaults, BacksteppingAndPchControllersHavePaperGains) {
  const Study s = ParseStudy(With([](json& d) {
                               d["controllers"] = json::array({{{"type", "backstepping"}}, {{"type", "pch"}}});
                             }),
                             kFile);
  ASSERT_EQ(s.controllers.size(), 2u);
  EXPECT_EQ(s.controllers[0].name, "backstepping");
  EXPECT_EQ(s.controllers[0].params.type, ControllerType::kBackstepping);
  EXPECT_EQ(s.controllers[0].params.backstepping.k1(1), 1000.0);
  EXPECT_EQ(s.controllers[0].params.backstepping.k2(0), 200000.0);
  EXPECT_EQ(s.controllers[1].name, "pch");
  EXPECT_EQ(s.controllers[1].params.type, ControllerType::kPch);
  EXPECT_EQ(s.controllers[1].params.pch.KP(1), 20000.0);
  EXPECT_EQ(s.controllers[1].params.pch.KD(0), 10000.0);
  EXPECT_EQ(s.controllers[1].params.pch.a(0), 0.05);
}

TEST(SpecDefaults, PlantScenarioAndHorizonAreThePapers) {
  const Study s = ParseStudy(Minimal(), kFile);
  // The printed model, no mismatch, no friction.
  EXPECT_EQ(s.plant.model, ModelType::kPaper);
  EXPECT_EQ(s.controller_model, ModelType::kPaper);
  EXPECT_EQ(s.plant.inertia_scale, 1.0);
  EXPECT_EQ(s.plant.viscous_friction, (std::array<double, 2>{0.0, 0.0}));
  EXPECT_EQ(s.plant.coulomb_friction, (std::array<double, 2>{0.0, 0.0}));
  // Section V: step to qd = (1, 1) rad from rest at q = 0, horizon 2 s.
  EXPECT_EQ(s.simulation.duration, 2.0);
  ASSERT_EQ(s.scenarios.size(), 1u);
  const ScenarioOptions& sc = s.scenarios[0];
  EXPECT_EQ(sc.reference.type, ReferenceType::kStep);
  EXPECT_EQ(sc.reference.target, (std::array<double, 2>{1.0, 1.0}));
  EXPECT_EQ(sc.initial_state, (std::array<double, 4>{0.0, 0.0, 0.0, 0.0}));
  EXPECT_TRUE(sc.disturbances.empty());
  EXPECT_FALSE(sc.actuator.torque_limit.has_value());
  EXPECT_FALSE(sc.actuator.sample_time.has_value());
  EXPECT_EQ(sc.plant.model, ModelType::kPaper);
}

TEST(SpecDefaults, CosineReferenceIsThePapersTracking) {
  const Study s = ParseStudy(With([](json& d) { Scenario(d)["reference"] = {{"type", "cosine"}}; }), kFile);
  const ReferenceOptions& r = s.scenarios[0].reference;
  // q1d = 1 − cos(πt), q2d = 0.5 − 0.5 cos(πt).
  EXPECT_EQ(r.type, ReferenceType::kCosine);
  EXPECT_EQ(r.offset, (std::array<double, 2>{1.0, 0.5}));
  EXPECT_EQ(r.amplitude, (std::array<double, 2>{1.0, 0.5}));
  EXPECT_EQ(r.omega, M_PI);
}

TEST(SpecDefaults, ControllerModelFollowsPlantUnlessGiven) {
  const Study consistent = ParseStudy(With([](json& d) { d["plant"] = {{"model", "consistent"}}; }), kFile);
  EXPECT_EQ(consistent.plant.model, ModelType::kConsistent);
  EXPECT_EQ(consistent.controller_model, ModelType::kConsistent);
  EXPECT_EQ(consistent.scenarios[0].plant.model, ModelType::kConsistent);

  const Study mismatch = ParseStudy(With([](json& d) {
                                      d["plant"] = {{"model", "consistent"}};
                                      d["controller_model"] = "paper";
                                    }),
                                    kFile);
  EXPECT_EQ(mismatch.plant.model, ModelType::kConsistent);
  EXPECT_EQ(mismatch.controller_model, ModelType::kPaper);
}

TEST(SpecDefaults, ScenarioPlantOverridesOnlyWhatItNames) {
  const Study s =
      ParseStudy(With([](json& d) {
                   d["plant"] = {{"inertia_scale", 1.2}, {"coulomb_friction", {0.01, 0.02}}};
                   d["scenarios"].push_back({{"name", "rough"},
                                             {"reference", {{"type", "step"}}},
                                             {"plant", {{"viscous_friction", {0.1, 0.2}}, {"model", "consistent"}}}});
                 }),
                 kFile);
  ASSERT_EQ(s.scenarios.size(), 2u);
  const PlantOptions& plain = s.scenarios[0].plant;
  const PlantOptions& rough = s.scenarios[1].plant;
  EXPECT_EQ(plain.inertia_scale, 1.2);
  EXPECT_EQ(plain.viscous_friction, (std::array<double, 2>{0.0, 0.0}));
  EXPECT_EQ(plain.model, ModelType::kPaper);
  EXPECT_EQ(rough.inertia_scale, 1.2);                                     // inherited
  EXPECT_EQ(rough.coulomb_friction, (std::array<double, 2>{0.01, 0.02}));  // inherited
  EXPECT_EQ(rough.viscous_friction, (std::array<double, 2>{0.1, 0.2}));    // overridden
  EXPECT_EQ(rough.model, ModelType::kConsistent);                          // overridden
  EXPECT_EQ(s.controller_model, ModelType::kPaper);  // follows the study's plant, not a scenario's
}

TEST(SpecDefaults, NullMeansAbsent) {
  const Study s = ParseStudy(With([](json& d) {
                               d["simulation"] = {{"duration", nullptr}};
                               Scenario(d)["torque_limit"] = nullptr;
                               Controller(d)["beta"] = nullptr;
                             }),
                             kFile);
  EXPECT_EQ(s.simulation.duration, 2.0);
  EXPECT_FALSE(s.scenarios[0].actuator.torque_limit.has_value());
  EXPECT_FALSE(s.controllers[0].params.beta.has_value());
}

TEST(SpecDefaults, NameFromFileStemAndSourceKept) {
  const json doc = Minimal();
  const Study s = ParseStudy(doc, "some/dir/my_study.json");
  EXPECT_EQ(s.name, "my_study");
  EXPECT_EQ(s.file, "some/dir/my_study.json");
  EXPECT_EQ(s.source, doc);
  EXPECT_EQ(ParseStudy(With([](json& d) { d["name"] = "named"; }), kFile).name, "named");
}

// A stem that is not a valid name would otherwise reach output file names.
TEST(SpecDefaults, NameFromFileStemFollowsTheNameRules) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"dir/my study (v2).json", "my_study_v2_"},
      {"dir/.hidden.json", "hidden"},
      {"a__b.json", "a_b"},
      {"dir/!!!.json", "_"},
      {"dir/.json", "study"},
      {"", "study"},
      {"dir/" + std::string(100, 'x') + ".json", std::string(64, 'x')},
      {"dir/" + std::string(63, 'x') + "__y.json", std::string(63, 'x') + "_"},
  };
  for (const auto& [file, name] : cases) {
    const std::string expected = name;  // a copy the lambda below can capture (C++17)
    EXPECT_EQ(NameFromFileStem(file), expected) << file;
    const Study s = ParseStudy(Minimal(), file);
    EXPECT_EQ(s.name, expected) << file;
    // The derived name passes the check an explicit "name" gets.
    EXPECT_NO_THROW(ParseStudy(With([&](json& d) { d["name"] = expected; }), kFile)) << expected;
  }
}

TEST(SpecDefaults, ExplicitValuesAreRead) {
  const Study s = ParseStudy(
      With([](json& d) {
        d["simulation"] = {
            {"duration", 0.5}, {"output_step", 0.001}, {"rtol", 1e-8}, {"atol", 1e-11}, {"max_steps", 1234}};
        d["metrics"] = {{"settling_band", 0.05}, {"disturbance_band", 0.002}, {"torque_reversal_band", 0.05}};
        Scenario(d)["reference"] = {{"type", "step"}, {"target", {0.3, -0.4}}};
        Scenario(d)["initial_state"] = {0.1, 0.2, 0.3, 0.4};
        Scenario(d)["disturbances"] = OneDisturbance({{"joint", 2}, {"start", 0.1}, {"end", 0.2}, {"torque", -0.5}});
        Scenario(d)["torque_limit"] = {3.0, 4.0};
        Scenario(d)["sample_time"] = 0.001;
        Controller(d) = {{"type", "hybrid"},
                         {"name", "h1"},
                         {"T_C", 0.05},
                         {"t1", 0.01},
                         {"beta", 0.02},
                         {"pch", {{"KP", {1, 2}}, {"KD", {3, 4}}, {"a", {0.5, 0.01, 0.2}}}},
                         {"backstepping", {{"k1", {5, 6}}, {"k2", {7, 8}}}}};
      }),
      kFile);
  EXPECT_EQ(s.simulation.duration, 0.5);
  EXPECT_EQ(s.simulation.output_step, 0.001);
  EXPECT_EQ(s.simulation.integrator.rtol, 1e-8);
  EXPECT_EQ(s.simulation.integrator.atol, 1e-11);
  EXPECT_EQ(s.simulation.integrator.max_steps, 1234);
  EXPECT_EQ(s.metrics.settling_band, 0.05);
  EXPECT_EQ(s.metrics.disturbance_band, 0.002);
  EXPECT_EQ(s.metrics.torque_reversal_band, 0.05);
  const ScenarioOptions& sc = s.scenarios[0];
  EXPECT_EQ(sc.reference.target, (std::array<double, 2>{0.3, -0.4}));
  EXPECT_EQ(sc.initial_state, (std::array<double, 4>{0.1, 0.2, 0.3, 0.4}));
  ASSERT_EQ(sc.disturbances.size(), 1u);
  EXPECT_EQ(sc.disturbances[0].joint, 1);  // 1-based in the file, 0-based in the struct
  EXPECT_EQ(sc.disturbances[0].start, 0.1);
  EXPECT_EQ(sc.disturbances[0].end, 0.2);
  EXPECT_EQ(sc.disturbances[0].torque, -0.5);
  EXPECT_EQ(sc.actuator.torque_limit, (std::array<double, 2>{3.0, 4.0}));
  EXPECT_EQ(sc.actuator.sample_time, 0.001);
  const ControllerParams<double>& p = s.controllers[0].params;
  EXPECT_EQ(s.controllers[0].name, "h1");
  EXPECT_EQ(p.T_C, 0.05);
  EXPECT_EQ(p.t1, 0.01);
  EXPECT_EQ(p.beta, 0.02);
  EXPECT_EQ(p.pch.KP(1), 2.0);
  EXPECT_EQ(p.pch.KD(0), 3.0);
  EXPECT_EQ(p.pch.a(2), 0.2);
  EXPECT_EQ(p.backstepping.k1(1), 6.0);
  EXPECT_EQ(p.backstepping.k2(0), 7.0);
  // A scalar torque limit applies to both joints.
  const Study scalar = ParseStudy(With([](json& d) { Scenario(d)["torque_limit"] = 2.5; }), kFile);
  EXPECT_EQ(scalar.scenarios[0].actuator.torque_limit, (std::array<double, 2>{2.5, 2.5}));
}

// ---------------------------------------------------------------------------
// Errors: a SpecError at the right JSON pointer, naming file, pointer and value.

TEST(SpecErrors, UnknownKeysAtEveryLevel) {
  EXPECT_TRUE(FailsAt(With([](json& d) { d["durashun"] = 2; }), "/durashun", "durashun"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["plant"] = {{"mass", 1}}; }), "/plant/mass", "mass"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["simulation"] = {{"dt", 1e-3}}; }), "/simulation/dt", "dt"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["metrics"] = {{"band", 0.1}}; }), "/metrics/band", "band"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Scenario(d)["speed"] = 1; }), "/scenarios/0/speed", "speed"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Scenario(d)["reference"]["omega"] = 1; }), "/scenarios/0/reference/omega",
                      "omega"));  // omega belongs to the cosine reference only
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Scenario(d)["reference"] = {{"type", "cosine"}, {"target", {1, 1}}};
                      }),
                      "/scenarios/0/reference/target", "target"));
  EXPECT_TRUE(FailsAt(
      With([](json& d) {
        Scenario(d)["disturbances"] = OneDisturbance({{"joint", 1}, {"start", 0.1}, {"torque", 1}, {"shape", "step"}});
      }),
      "/scenarios/0/disturbances/0/shape", "shape"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Scenario(d)["plant"] = {{"mass", 1}}; }), "/scenarios/0/plant/mass", "mass"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["k1"] = {1, 1}; }), "/controllers/0/k1", "k1"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d) = {{"type", "backstepping"}, {"KP", {1, 1}}};
                      }),
                      "/controllers/0/KP", "KP"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d) = {{"type", "pch"}, {"k2", {1, 1}}};
                      }),
                      "/controllers/0/k2", "k2"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["pch"] = {{"Kp", {1, 1}}}; }), "/controllers/0/pch/Kp", "Kp"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d)["backstepping"] = {{"k3", {1, 1}}};
                      }),
                      "/controllers/0/backstepping/k3", "k3"));
}

// RFC 6901: in a JSON pointer "~" is written "~0" and "/" is written "~1",
// so that the pointer addresses the key and nothing else.
TEST(SpecErrors, PointerEscapesKeysPerRfc6901) {
  EXPECT_TRUE(FailsAt(With([](json& d) { d["a/b"] = 1; }), "/a~1b", "a/b"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["m~n"] = 1; }), "/m~0n", "m~n"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["plant"] = {{"x/y", 1}}; }), "/plant/x~1y", "x/y"));
  // The pointer must resolve, in the document, to the offending member.
  const json doc = With([](json& d) { Scenario(d)["k/2"] = 7; });
  try {
    ParseStudy(doc, kFile);
    FAIL() << "no error";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), "/scenarios/0/k~12");
    const json::json_pointer ptr(e.pointer());
    EXPECT_TRUE(doc.contains(ptr)) << e.pointer();
  }
}

TEST(SpecErrors, WrongTypesAndRanges) {
  const auto sim = [](json value, const char* key) { return With([&](json& d) { d["simulation"] = {{key, value}}; }); };
  EXPECT_TRUE(FailsAt(sim("100", "max_steps"), "/simulation/max_steps", "\"100\""));
  EXPECT_TRUE(FailsAt(sim(10.5, "max_steps"), "/simulation/max_steps", "10.5"));
  EXPECT_TRUE(FailsAt(sim(-1, "max_steps"), "/simulation/max_steps", "-1"));
  EXPECT_TRUE(FailsAt(sim(0, "max_steps"), "/simulation/max_steps", "0"));
  EXPECT_TRUE(FailsAt(sim("2", "duration"), "/simulation/duration", "\"2\""));
  EXPECT_TRUE(FailsAt(sim(true, "duration"), "/simulation/duration", "true"));
  EXPECT_TRUE(FailsAt(sim(-1.5, "duration"), "/simulation/duration", "-1.5"));
  EXPECT_TRUE(FailsAt(sim(0, "duration"), "/simulation/duration", "0"));
  EXPECT_TRUE(FailsAt(sim(0, "rtol"), "/simulation/rtol", "0"));
  EXPECT_TRUE(FailsAt(sim(-0.5, "rtol"), "/simulation/rtol", "-0.5"));
  EXPECT_TRUE(FailsAt(sim(0, "atol"), "/simulation/atol", "0"));
  EXPECT_TRUE(FailsAt(sim("rk45", "integrator"), "/simulation/integrator", "\"rk45\""));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        d["simulation"] = {{"duration", 1}, {"output_step", 2}};
                      }),
                      "/simulation/output_step", "2"));
  // A non-finite number can only come from a document built in memory.
  EXPECT_TRUE(FailsAt(sim(std::numeric_limits<double>::infinity(), "duration"), "/simulation/duration", ""));
  EXPECT_TRUE(FailsAt(sim(std::nan(""), "rtol"), "/simulation/rtol", ""));

  EXPECT_TRUE(FailsAt(With([](json& d) { d["version"] = 2; }), "/version", "2"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["description"] = 5; }), "/description", "5"));
  EXPECT_TRUE(FailsAt(json::array({1, 2}), "", "[1,2]"));  // the document itself must be an object
  EXPECT_TRUE(FailsAt(With([](json& d) { d["name"] = "a b"; }), "/name", "\"a b\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["plant"] = {{"model", "exact"}}; }), "/plant/model", "\"exact\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["plant"] = {{"inertia_scale", 0}}; }), "/plant/inertia_scale", "0"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        d["plant"] = {{"viscous_friction", {0.1, -0.2}}};
                      }),
                      "/plant/viscous_friction/1", "-0.2"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["controller_model"] = "ideal"; }), "/controller_model", "\"ideal\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["metrics"] = {{"settling_band", 1.5}}; }), "/metrics/settling_band", "1.5"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Scenario(d)["initial_state"] = {0, 0};
                      }),
                      "/scenarios/0/initial_state", "[0,0]"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Scenario(d)["reference"] = {{"target", {1, 1}}};
                      }),
                      "/scenarios/0/reference/type", ""));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Scenario(d)["reference"]["target"] = {1, "1"};
                      }),
                      "/scenarios/0/reference/target/1", "\"1\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { Scenario(d).erase("name"); }), "/scenarios/0/name", ""));
  EXPECT_TRUE(FailsAt(With([](json& d) { Scenario(d)["name"] = ".hidden"; }), "/scenarios/0/name", "\".hidden\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["type"] = "pid"; }), "/controllers/0/type", "\"pid\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["T_C"] = 0; }), "/controllers/0/T_C", "0"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["t1"] = -0.1; }), "/controllers/0/t1", "-0.1"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["beta"] = 0; }), "/controllers/0/beta", "0"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d) = {{"type", "backstepping"}, {"k1", {-1, 1}}};
                      }),
                      "/controllers/0/k1/0", "-1"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d)["backstepping"] = {{"k2", {1, 2, 3}}};
                      }),
                      "/controllers/0/backstepping/k2", "[1,2,3]"));
}

TEST(SpecErrors, MdMustBePositiveDefinite) {
  // a1 a3 − a2² = 1 − 4 < 0.
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d)["pch"] = {{"a", {1, 2, 1}}};
                      }),
                      "/controllers/0/pch/a", "not positive definite"));
  // a1 < 0.
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d) = {{"type", "pch"}, {"a", {-0.05, 0, 0.1}}};
                      }),
                      "/controllers/0/a", "-0.05"));
  // Semi-definite (a1 a3 = a2²) is not enough.
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Controller(d)["pch"] = {{"a", {1, 1, 1}}};
                      }),
                      "/controllers/0/pch/a", "not positive definite"));
  // The paper's Md is positive definite: 0.05·1e-4 − 1e-8 > 0.
  EXPECT_NO_THROW(ParseStudy(With([](json& d) { Controller(d)["pch"] = {{"a", {0.05, 1e-4, 1e-4}}}; }), kFile));
}

TEST(SpecErrors, ScenariosAndControllersLists) {
  EXPECT_TRUE(FailsAt(With([](json& d) { d.erase("scenarios"); }), "/scenarios", ""));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["scenarios"] = json::array(); }), "/scenarios", "[]"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d.erase("controllers"); }), "/controllers", ""));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["controllers"] = "hybrid"; }), "/controllers", "\"hybrid\""));
  EXPECT_TRUE(
      FailsAt(With([](json& d) { d["scenarios"].push_back(d["scenarios"][0]); }), "/scenarios/1/name", "\"s\""));
  // Two unnamed controllers of one type share the default name.
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        d["controllers"].push_back({{"type", "hybrid"}});
                      }),
                      "/controllers/1/name", "\"hybrid\""));
  EXPECT_TRUE(FailsAt(
      With([](json& d) {
        d["controllers"] = json::array({{{"type", "pch"}, {"name", "x"}}, {{"type", "backstepping"}, {"name", "x"}}});
      }),
      "/controllers/1/name", "\"x\""));
}

TEST(SpecErrors, Disturbances) {
  const auto dist = [](json d) { return With([&](json& doc) { Scenario(doc)["disturbances"] = OneDisturbance(d); }); };
  const std::string p = "/scenarios/0/disturbances/0";
  EXPECT_TRUE(FailsAt(dist({{"joint", 0}, {"start", 0.1}, {"torque", 1}}), p + "/joint", "0"));
  EXPECT_TRUE(FailsAt(dist({{"joint", 3}, {"start", 0.1}, {"torque", 1}}), p + "/joint", "3"));
  EXPECT_TRUE(FailsAt(dist({{"joint", 1.5}, {"start", 0.1}, {"torque", 1}}), p + "/joint", "1.5"));
  EXPECT_TRUE(FailsAt(dist({{"joint", "1"}, {"start", 0.1}, {"torque", 1}}), p + "/joint", "\"1\""));
  EXPECT_TRUE(FailsAt(dist({{"start", 0.1}, {"torque", 1}}), p + "/joint", ""));
  EXPECT_TRUE(FailsAt(dist({{"joint", 1}, {"start", 0.5}, {"end", 0.5}, {"torque", 1}}), p + "/end", "0.5"));
  EXPECT_TRUE(FailsAt(dist({{"joint", 1}, {"start", 0.5}, {"end", 0.25}, {"torque", 1}}), p + "/end", "0.25"));
  EXPECT_TRUE(FailsAt(dist({{"joint", 1}, {"start", -0.5}, {"torque", 1}}), p + "/start", "-0.5"));
  // The default horizon is 2 s: a disturbance starting at 5 s never acts.
  EXPECT_TRUE(FailsAt(dist({{"joint", 1}, {"start", 5}, {"torque", 1}}), p + "/start", "5"));
  EXPECT_TRUE(FailsAt(dist({{"joint", 1}, {"start", 0.1}}), p + "/torque", ""));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        Scenario(d)["disturbances"] = {{"joint", 1}};
                      }),
                      "/scenarios/0/disturbances", "joint"));
}

TEST(SpecErrors, Actuator) {
  const auto limit = [](json v) { return With([&](json& d) { Scenario(d)["torque_limit"] = v; }); };
  EXPECT_TRUE(FailsAt(limit(0), "/scenarios/0/torque_limit", "0"));
  EXPECT_TRUE(FailsAt(limit(-2), "/scenarios/0/torque_limit", "-2"));
  EXPECT_TRUE(FailsAt(limit({1, 0}), "/scenarios/0/torque_limit/1", "0"));
  EXPECT_TRUE(FailsAt(limit(json::array({1})), "/scenarios/0/torque_limit", "[1]"));
  EXPECT_TRUE(FailsAt(limit("big"), "/scenarios/0/torque_limit", "\"big\""));
  EXPECT_TRUE(FailsAt(With([](json& d) { Scenario(d)["sample_time"] = 0; }), "/scenarios/0/sample_time", "0"));
}

// A parameter path is a JSON pointer into the resolved study; an array index
// that does not fit std::size_t, or an empty one ("/controllers//T_C"), made
// nlohmann-json throw out_of_range (found by tests/fuzz/spec_fuzzer.cc), which
// escaped ParseStudy as a non-SpecError.
TEST(SpecErrors, TuningParameterPathMustNameANumber) {
  for (const std::string path : {"/controllers/99999999999999999999999/T_C", "/controllers/0/k1/18446744073709551616",
                                 "/controllers//T_C", "/controllers/0/k1/", "/scenarios/-", "/controllers/00/T_C",
                                 "/controllers/0/name", "", "/"}) {
    const json doc = With([&](json& d) {
      d["tuning"] = {{"parameters", {{{"path", path}, {"lower", 0.01}, {"upper", 1.0}}}},
                     {"objective", {{{"metric", "ise"}, {"joint", "sum"}}}}};
    });
    EXPECT_TRUE(FailsAt(doc, "/tuning/parameters/0/path", json(path).dump())) << path;
  }
  const json good = With([](json& d) {
    d["tuning"] = {{"parameters", {{{"path", "/controllers/0/T_C"}, {"lower", 0.01}, {"upper", 1.0}}}},
                   {"objective", {{{"metric", "ise"}, {"joint", "sum"}}}}};
  });
  EXPECT_EQ(ParseStudy(good, kFile).tuning->parameters.at(0).initial, 0.3);  // the paper's T_C (model-and-laws.md)
}

// A pointer that names no numeric field suggests the nearest one: the
// hybrid's gains sit one level down, under "backstepping" and "pch".
TEST(SpecErrors, TuningPathSuggestsTheNearestNumericField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/controllers/0/k1/0", "/controllers/0/backstepping/k1/0"},
      {"/controllers/0/KP/1", "/controllers/0/pch/KP/1"},
      {"/controllers/0/TC", "/controllers/0/T_C"},
      {"/controllers/0/backstepping/k1", "/controllers/0/backstepping/k1/0"},
      {"/scenarios/0/reference/target/2", "/scenarios/0/reference/target/0"},
  };
  for (const auto& [pointer, suggestion] : cases) {
    const std::string path = pointer;  // a copy the lambda below can capture (C++17)
    const json doc = With([&](json& d) {
      d["tuning"] = {{"parameters", {{{"path", path}, {"lower", 0.01}, {"upper", 1.0}}}},
                     {"objective", {{{"metric", "ise"}, {"joint", "sum"}}}}};
    });
    EXPECT_TRUE(FailsAt(doc, "/tuning/parameters/0/path", "did you mean \"" + suggestion + "\"?")) << path;
  }
}

// Per-joint fields take one number for both joints wherever torque_limit does.
TEST(SpecDefaults, PerJointFieldsTakeAScalar) {
  const json doc = With([](json& d) {
    d["plant"] = {{"coulomb_friction", 0.05}, {"viscous_friction", 0.2}};
    Controller(d) = {{"type", "hybrid"},
                     {"backstepping", {{"k1", 50}, {"k2", 400}}},
                     {"pch", {{"KP", 1000}, {"KD", 10}}}};
    Scenario(d)["torque_limit"] = 15;
  });
  const Study s = ParseStudy(doc, kFile);
  EXPECT_EQ(s.plant.coulomb_friction, (std::array<double, 2>{0.05, 0.05}));
  EXPECT_EQ(s.plant.viscous_friction, (std::array<double, 2>{0.2, 0.2}));
  const ControllerParams<double>& c = s.controllers[0].params;
  EXPECT_EQ(c.backstepping.k1, Eigen::Vector2d(50, 50));
  EXPECT_EQ(c.backstepping.k2, Eigen::Vector2d(400, 400));
  EXPECT_EQ(c.pch.KP, Eigen::Vector2d(1000, 1000));
  EXPECT_EQ(c.pch.KD, Eigen::Vector2d(10, 10));
  EXPECT_EQ(*s.scenarios[0].actuator.torque_limit, (std::array<double, 2>{15, 15}));
  // Written out per joint, so tuning pointers reach each joint.
  const json resolved = ResolvedJson(s);
  EXPECT_EQ(resolved["plant"]["coulomb_friction"], json::array({0.05, 0.05}));
  EXPECT_EQ(resolved["controllers"][0]["backstepping"]["k1"], json::array({50, 50}));
  // The scalar obeys the same bound as each entry.
  EXPECT_TRUE(FailsAt(With([](json& d) { d["plant"] = {{"coulomb_friction", -0.05}}; }), "/plant/coulomb_friction",
                      "-0.05"));
  EXPECT_TRUE(FailsAt(With([](json& d) { Controller(d)["backstepping"] = {{"k1", 0}}; }),
                      "/controllers/0/backstepping/k1", "0"));
}

// An unknown NLopt algorithm lists the names that are accepted.
TEST(SpecErrors, UnknownAlgorithmListsTheValidNames) {
  const json doc = With([](json& d) {
    d["tuning"] = {{"parameters", {{{"path", "/controllers/0/T_C"}, {"lower", 0.01}, {"upper", 1.0}}}},
                   {"objective", {{{"metric", "ise"}, {"joint", "sum"}}}},
                   {"optimizer", {{"algorithm", "GN_DIRECTL"}}}};
  });
  EXPECT_TRUE(FailsAt(doc, "/tuning/optimizer/algorithm", "GN_DIRECT_L, "));
  EXPECT_TRUE(FailsAt(doc, "/tuning/optimizer/algorithm", "LN_BOBYQA"));
}

// NLopt's gradient algorithms (gradient.h) need a cost with a gradient: the
// error names the field that has none.
TEST(SpecErrors, GradientAlgorithmsNeedTheCostsGradient) {
  const auto tuning = [](const std::string& algorithm, const json& objective) {
    return With([&](json& d) {
      d["tuning"] = {{"parameters", {{{"path", "/controllers/0/T_C"}, {"lower", 0.01}, {"upper", 1.0}}}},
                     {"objective", objective},
                     {"optimizer", {{"algorithm", algorithm}}}};
    });
  };
  const json ise = {{{"metric", "ise"}, {"joint", "sum"}}};
  EXPECT_EQ(ParseStudy(tuning("LD_MMA", ise), kFile).tuning->optimizer.algorithm, "LD_MMA");
  EXPECT_TRUE(FailsAt(tuning("LD_SLSQP", {{{"metric", "torque_reversals"}}}), "/tuning/objective/0/metric",
                      "\"LD_SLSQP\" needs the cost's gradient: torque_reversals"));
  EXPECT_TRUE(FailsAt(tuning("LD_AUGLAG", ise), "/tuning/optimizer/algorithm",
                      "LD_MMA, LD_CCSAQ, LD_SLSQP, LD_LBFGS, LD_TNEWTON_PRECOND_RESTART"));
  EXPECT_TRUE(FailsAt(tuning("LD_MMMA", ise), "/tuning/optimizer/algorithm", "with gradients: LD_MMA"));
  json other_parameter = tuning("LD_LBFGS", ise);
  other_parameter["tuning"]["parameters"][0] = {{"path", "/plant/inertia_scale"}, {"lower", 0.5}, {"upper", 2}};
  EXPECT_TRUE(FailsAt(other_parameter, "/tuning/parameters/0/path", "controller gains only"));
  json pareto = tuning("LD_MMA", ise);
  pareto["tuning"].erase("objective");
  pareto["pareto"] = {{"objectives", {{{"metric", "ise"}, {"joint", 1}}, {{"metric", "ise"}, {"joint", 2}}}}};
  EXPECT_TRUE(FailsAt(pareto, "/tuning/optimizer/algorithm", "a pareto study needs a derivative-free"));
}

TEST(SpecErrors, Rk4NeedsAStepAndOnlyRk4TakesOne) {
  EXPECT_TRUE(FailsAt(With([](json& d) { d["simulation"] = {{"integrator", "rk4"}}; }), "/simulation/step", "step"));
  EXPECT_TRUE(FailsAt(With([](json& d) { d["simulation"] = {{"step", 1e-4}}; }), "/simulation/step", "rk4"));
  EXPECT_TRUE(FailsAt(With([](json& d) {
                        d["simulation"] = {{"integrator", "rk4"}, {"step", 0}};
                      }),
                      "/simulation/step", "0"));
  const Study s = ParseStudy(With([](json& d) { d["simulation"] = {{"integrator", "rk4"}, {"step", 1e-4}}; }), kFile);
  EXPECT_EQ(s.simulation.integrator.type, IntegratorType::kRk4);
  EXPECT_EQ(s.simulation.integrator.rk4_step, 1e-4);
  // The step budget must cover the fixed steps of the horizon (2 s / 1e-4 s).
  EXPECT_GE(s.simulation.integrator.max_steps, 20000);
}

// ---------------------------------------------------------------------------
// Files.

class SpecFiles : public scaratune_test::TempDirTest {};

TEST_F(SpecFiles, LoadsAFile) {
  const std::string path = Write("file_study.json", Minimal().dump(2));
  const Study s = LoadStudy(path);
  EXPECT_EQ(s.file, path);
  EXPECT_EQ(s.name, "file_study");
  EXPECT_EQ(s.source, Minimal());
}

TEST_F(SpecFiles, MalformedJsonNamesLineAndColumn) {
  const std::string path = Write("broken.json", "{\n  \"scenarios\": [\n    {\"name\": \"s\",, }\n  ]\n}\n");
  try {
    LoadStudy(path);
    FAIL() << "no error";
  } catch (const SpecError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("line 3"), std::string::npos) << what;  // the doubled comma is on line 3
    EXPECT_NE(what.find("column"), std::string::npos) << what;
    EXPECT_EQ(e.file(), path);
  }
}

// A number beyond the range of a double is rejected by nlohmann-json's lexer
// before the document exists; the error still names its pointer.
TEST_F(SpecFiles, OverflowingNumberIsAnErrorAtItsPointer) {
  const std::string body = Minimal().dump().substr(1);
  for (const auto& [text, pointer, shown] : std::vector<std::array<std::string, 3>>{
           {"{\"simulation\": {\"duration\": 1e999}, " + body, "/simulation/duration", "1e999"},
           {"{\"simulation\": {\"rtol\": -1e999}, " + body, "/simulation/rtol", "-1e999"},
           {"{\"plant\": {\"viscous_friction\": [0, 2e400]}, " + body, "/plant/viscous_friction/1", "2e400"},
           {"{\"scenarios\": [{\"name\": \"s\", \"reference\": {\"type\": \"step\"}}, "
            "{\"name\": \"t\", \"reference\": {\"type\": \"step\", \"target\": [[], 1e999]}}], "
            "\"controllers\": [{\"type\": \"hybrid\"}]}",
            "/scenarios/1/reference/target/1", "1e999"},
       }) {
    SCOPED_TRACE(text);
    const std::string path = Write("huge.json", text);
    try {
      LoadStudy(path);
      ADD_FAILURE() << "no error for " << shown;
    } catch (const SpecError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.pointer(), pointer) << what;
      EXPECT_EQ(what.find(path + ": " + pointer + ": expected a finite number, got " + shown), 0u) << what;
    }
  }
}

// nlohmann-json keeps the last of two equal keys; a study file must not
// depend on that: the duplicate is an error at its pointer.
TEST_F(SpecFiles, DuplicateKeyIsAnErrorAtItsPointer) {
  for (const auto& [text, pointer] : std::vector<std::array<std::string, 2>>{
           {R"({"name": "a", "name": "a", "scenarios": [], "controllers": []})", "/name"},
           {R"({"simulation": {"duration": 1, "duration": 1}, "scenarios": [], "controllers": []})",
            "/simulation/duration"},
           {R"({"scenarios": [{"name": "s", "reference": {"type": "step"}},
                              {"name": "t", "reference": {"type": "step", "type": "step"}}],
                "controllers": [{"type": "hybrid"}]})",
            "/scenarios/1/reference/type"},
           {R"({"scenarios": [[1, {"a/b": 1, "a/b": 2}]], "controllers": []})", "/scenarios/0/1/a~1b"},
           // Equal keys in different objects are fine; only the second "x" in one object is not.
           {R"({"x": {"x": 1}, "y": [{"x": 1}, {"x": 2}], "x": 3})", "/x"},
       }) {
    SCOPED_TRACE(text);
    const std::string path = Write("dup.json", text);
    try {
      LoadStudy(path);
      ADD_FAILURE() << "no error";
    } catch (const SpecError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.pointer(), pointer) << what;
      EXPECT_NE(what.find(path + ": " + pointer + ": duplicate key"), std::string::npos) << what;
    }
  }
  // The same keys in sibling objects are not duplicates.
  const std::string ok = Write("ok.json", R"({"scenarios": [{"name": "s", "reference": {"type": "step"}},
                                                           {"name": "t", "reference": {"type": "step"}}],
                                              "controllers": [{"type": "hybrid", "pch": {"a": [1, 0, 1]}},
                                                              {"type": "pch", "name": "p", "a": [1, 0, 1]}]})");
  EXPECT_NO_THROW(LoadStudy(ok));
}

// NaN and Infinity are not JSON: a syntax error with line and column.
TEST_F(SpecFiles, NanAndInfinityLiteralsAreSyntaxErrors) {
  for (const std::string literal : {"NaN", "Infinity", "-Infinity", "nan", "inf"}) {
    SCOPED_TRACE(literal);
    const std::string path = Write("literal.json", "{\n  \"simulation\":\n    {\"duration\": " + literal + "}}");
    try {
      LoadStudy(path);
      ADD_FAILURE() << "no error";
    } catch (const SpecError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.pointer(), "");
      EXPECT_NE(what.find(path + ": invalid JSON: "), std::string::npos) << what;
      EXPECT_NE(what.find("line 3, column"), std::string::npos) << what;
    }
  }
}

TEST_F(SpecFiles, MissingFileIsASpecError) {
  const std::string path = dir_ + "/does_not_exist.json";
  try {
    LoadStudy(path);
    FAIL() << "no error";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST_F(SpecFiles, ErrorsNameTheFile) {
  const std::string path = Write("bad.json", With([](json& d) { d["simulation"] = {{"rtol", 2.5}}; }).dump());
  try {
    LoadStudy(path);
    FAIL() << "no error";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.pointer(), "/simulation/rtol");
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("/simulation/rtol"), std::string::npos) << what;
    EXPECT_NE(what.find("2.5"), std::string::npos) << what;  // the value found
  }
}

// ---------------------------------------------------------------------------
// ToJson(ControllerSpec) reads back as the same controller.

void ExpectSameController(const ControllerSpec& a, const ControllerSpec& b) {
  EXPECT_EQ(a.name, b.name);
  const ControllerParams<double>& p = a.params;
  const ControllerParams<double>& q = b.params;
  EXPECT_EQ(p.type, q.type);
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(p.backstepping.k1(j), q.backstepping.k1(j));
    EXPECT_EQ(p.backstepping.k2(j), q.backstepping.k2(j));
    EXPECT_EQ(p.pch.KP(j), q.pch.KP(j));
    EXPECT_EQ(p.pch.KD(j), q.pch.KD(j));
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(p.pch.a(i), q.pch.a(i));
  EXPECT_EQ(p.T_C, q.T_C);
  EXPECT_EQ(p.t1, q.t1);
  EXPECT_EQ(p.beta, q.beta);
}

TEST(SpecRoundTrip, ControllerToJsonParsesBack) {
  const json controllers = json::parse(R"([
    {"type": "hybrid", "name": "h_beta", "T_C": 0.123456789012345, "t1": 0.001, "beta": 0.07,
     "pch": {"KP": [1.5e5, 2.5e4], "KD": [9000, 0], "a": [0.3, -0.01, 0.2]},
     "backstepping": {"k1": [900, 1100], "k2": [1.9e5, 2.1e5]}},
    {"type": "hybrid", "name": "h_plain"},
    {"type": "backstepping", "name": "bs", "k1": [0.1, 3.3], "k2": [44, 5.55e5]},
    {"type": "pch", "KP": [7, 8], "KD": [0.5, 0.25], "a": [2, 0.5, 1]}
  ])");
  json doc = Minimal();
  doc["controllers"] = controllers;
  const Study first = ParseStudy(doc, kFile);
  ASSERT_EQ(first.controllers.size(), 4u);
  ASSERT_TRUE(first.controllers[0].params.beta.has_value());
  json again = Minimal();
  again["controllers"] = json::array();
  for (const ControllerSpec& c : first.controllers) again["controllers"].push_back(ToJson(c));
  // Through text as well, as a study file would be written and read.
  const Study second = ParseStudy(json::parse(again.dump()), kFile);
  ASSERT_EQ(second.controllers.size(), first.controllers.size());
  for (std::size_t i = 0; i < first.controllers.size(); ++i) {
    SCOPED_TRACE(first.controllers[i].name);
    ExpectSameController(first.controllers[i], second.controllers[i]);
  }
  EXPECT_EQ(second.controllers[3].name, "pch");
  EXPECT_FALSE(second.controllers[1].params.beta.has_value());
}


// One rule per option: the spec reader accepts a value exactly when the
// options struct's IsValid (which Simulate and ComputeMetrics check on entry)
// accepts it, and reports IsValid's own message at the field's pointer.
struct OptionCase {
  const char* block;   // "/simulation", "/plant", "/metrics", "/scenarios/0" or "/scenarios/0/sensor"
  const char* key;     // JSON key (an array element: "viscous_friction" with element 1)
  int element;         // -1 for a scalar
  std::function<bool(double, std::string*)> is_valid;  // IsValid of the struct with that value set
};

json DocWith(const OptionCase& c, double value) {
  return With([&](json& d) {
    json* block = nullptr;
    if (std::string(c.block) == "/scenarios/0") {
      block = &Scenario(d);
    } else if (std::string(c.block) == "/scenarios/0/sensor") {
      Scenario(d)["sample_time"] = 0.001;  // a sensor belongs to a sampled controller
      block = &Scenario(d)["sensor"];
    } else {
      block = &d[std::string(c.block).substr(1)];
    }
    if (c.element < 0) {
      (*block)[c.key] = value;
    } else {
      (*block)[c.key] = {1.0, 1.0};
      (*block)[c.key][c.element] = value;
    }
  });
}

TEST(SpecOptions, ReaderAppliesTheLibrarysIsValidAtThePointer) {
  const auto integrator = [](void (*set)(IntegratorOptions*, double)) {
    return [set](double v, std::string* error) {
      IntegratorOptions o;
      set(&o, v);
      return o.IsValid(error);
    };
  };
  const auto plant = [](void (*set)(PlantOptions*, double)) {
    return [set](double v, std::string* error) {
      PlantOptions o;
      set(&o, v);
      return o.IsValid(error);
    };
  };
  const auto metrics = [](void (*set)(MetricsOptions*, double)) {
    return [set](double v, std::string* error) {
      MetricsOptions o;
      set(&o, v);
      return o.IsValid(error);
    };
  };
  const auto actuator = [](void (*set)(ActuatorOptions*, double)) {
    return [set](double v, std::string* error) {
      ActuatorOptions o;
      set(&o, v);
      return o.IsValid(error);
    };
  };
  const auto sensor = [](void (*set)(SensorOptions*, double)) {
    return [set](double v, std::string* error) {
      SensorOptions o;
      set(&o, v);
      return o.IsValid(error);
    };
  };
  const std::vector<OptionCase> cases = {
      {"/simulation", "rtol", -1, integrator([](IntegratorOptions* o, double v) { o->rtol = v; })},
      {"/simulation", "atol", -1, integrator([](IntegratorOptions* o, double v) { o->atol = v; })},
      {"/simulation", "max_steps", -1,
       integrator([](IntegratorOptions* o, double v) { o->max_steps = static_cast<long>(v); })},
      {"/plant", "inertia_scale", -1, plant([](PlantOptions* o, double v) { o->inertia_scale = v; })},
      {"/plant", "viscous_friction", 1, plant([](PlantOptions* o, double v) { o->viscous_friction[1] = v; })},
      {"/plant", "coulomb_friction", 0, plant([](PlantOptions* o, double v) { o->coulomb_friction[0] = v; })},
      {"/plant", "coulomb_velocity", -1, plant([](PlantOptions* o, double v) { o->coulomb_velocity = v; })},
      {"/metrics", "settling_band", -1, metrics([](MetricsOptions* o, double v) { o->settling_band = v; })},
      {"/metrics", "disturbance_band", -1, metrics([](MetricsOptions* o, double v) { o->disturbance_band = v; })},
      {"/metrics", "torque_reversal_band", -1,
       metrics([](MetricsOptions* o, double v) { o->torque_reversal_band = v; })},
      {"/scenarios/0", "torque_limit", 1,
       actuator([](ActuatorOptions* o, double v) { o->torque_limit = std::array<double, 2>{1.0, v}; })},
      {"/scenarios/0", "torque_limit", -1,
       actuator([](ActuatorOptions* o, double v) { o->torque_limit = std::array<double, 2>{v, v}; })},
      {"/scenarios/0", "sample_time", -1, actuator([](ActuatorOptions* o, double v) { o->sample_time = v; })},
      {"/scenarios/0/sensor", "noise_std", 1, sensor([](SensorOptions* o, double v) { o->noise_std = {1.0, v}; })},
      {"/scenarios/0/sensor", "velocity_noise_std", 0,
       sensor([](SensorOptions* o, double v) { o->velocity_noise_std = {v, 1.0}; })},
      {"/scenarios/0/sensor", "resolution", 1, sensor([](SensorOptions* o, double v) { o->resolution = {1.0, v}; })},
  };
  // Boundaries of every rule above and values on both sides of them.
  const double values[] = {-1.0, -1e-300, 0.0, 1e-300, 1e-14, 1e-13, 5e-13, 1e-6, 0.02, 0.5, 0.999999, 1.0, 1.5,
                           2.0, 1e9, 1e9 + 1, 1e12};
  int accepted = 0, rejected = 0;
  for (const OptionCase& c : cases) {
    for (double v : values) {
      if (std::string(c.key) == "max_steps" && std::floor(v) != v) continue;  // not an integer: a type error
      std::string error;
      const bool valid = c.is_valid(v, &error);
      // The reader's own limit on the number of samples (duration 2 s / 1e7), not a range of the option.
      if (std::string(c.key) == "sample_time" && valid && 2.0 / v > 1e7) continue;
      const std::string pointer =
          std::string(c.block) + "/" + c.key + (c.element >= 0 ? "/" + std::to_string(c.element) : "");
      SCOPED_TRACE(pointer + " = " + json(v).dump());
      const json doc = DocWith(c, v);
      if (valid) {
        ++accepted;
        EXPECT_NO_THROW(ParseStudy(doc, kFile));
      } else {
        ++rejected;
        EXPECT_TRUE(FailsAt(doc, pointer, json(v).dump()));
        // IsValid's "<field>: <rule>, got <value>": the reader gives the rule (and the value as written).
        std::string rule = error.substr(0, error.rfind(", got "));
        const std::size_t colon = rule.find(": ");
        if (colon != std::string::npos && rule.substr(0, colon).find(' ') == std::string::npos) rule = rule.substr(colon + 2);
        try {
          ParseStudy(doc, kFile);
        } catch (const SpecError& e) {
          EXPECT_NE(std::string(e.what()).find(": " + pointer + ": " + rule), std::string::npos)
              << e.what() << " vs IsValid: " << error;
        }
      }
    }
  }
  EXPECT_GT(accepted, 40);  // both sides of every rule were exercised
  EXPECT_GT(rejected, 40);
}

// The library checks its options on entry: invalid ones reaching Simulate or
// ComputeMetrics (past no spec reader) are an error, not a silent run; inside
// SimulateRun that error becomes the run's internal_error status, which the
// cost reports as failure kind "internal".
TEST(SpecOptions, LibraryChecksOptionsOnEntry) {
  const ControllerParams<double> controller;
  {
    ScenarioOptions scenario;
    SimulationOptions options;
    options.integrator.rtol = 1e-14;
    EXPECT_THROW(Simulate<double>(ModelType::kPaper, controller, scenario, options), std::invalid_argument);
    options.integrator.rtol = 1e-6;
    options.integrator.radau_fixed_step = -1e-3;
    EXPECT_THROW(Simulate<double>(ModelType::kPaper, controller, scenario, options), std::invalid_argument);
    options.integrator.radau_fixed_step = 0.0;
    scenario.plant.coulomb_velocity = 0.0;
    EXPECT_THROW(Simulate<double>(ModelType::kPaper, controller, scenario, options), std::invalid_argument);
    scenario.plant.coulomb_velocity = 0.01;
    scenario.actuator.sample_time = -0.01;
    EXPECT_THROW(Simulate<double>(ModelType::kPaper, controller, scenario, options), std::invalid_argument);
    scenario.actuator.sample_time = 0.01;
    SensorOptions sensor;
    sensor.resolution = {1e-4, -1e-4};
    scenario.sensor = sensor;
    EXPECT_THROW(Simulate<double>(ModelType::kPaper, controller, scenario, options), std::invalid_argument);
  }
  {
    Study study = ParseStudy(With([](json& d) { d["simulation"] = {{"duration", 0.05}}; }), kFile);
    RunRecord ok;
    SimulateRun(study, &ok);
    ASSERT_EQ(ok.result.status, SolverStatus::kOk) << ok.result.message;
    ASSERT_TRUE(ok.metrics.has_value());
    const ClosedLoop<double> loop(study.controller_model, study.controllers[0].params, study.scenarios[0]);
    MetricsOptions bad;
    bad.settling_band = 1.0;
    EXPECT_THROW(ComputeMetrics(loop, ok.result, bad), std::invalid_argument);

    study.simulation.integrator.atol = -1.0;  // past the spec reader
    RunRecord run;
    SimulateRun(study, &run);
    EXPECT_EQ(run.result.status, SolverStatus::kInternalError);
    EXPECT_STREQ(ToString(run.result.status), "internal_error");
    EXPECT_NE(run.result.message.find("atol"), std::string::npos) << run.result.message;
    EXPECT_FALSE(run.metrics.has_value());
    EXPECT_STREQ(FailureKind(run.result.status), "internal");
  }
}

}  // namespace spec_test
}  // namespace scaratune
