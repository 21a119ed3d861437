// `scaratune tune` and `scaratune compare` (src/cli/main.cc) as separate
// processes: the files they write, their agreement with `simulate` and with
// closed-form values, and the exit code and report of every tuning input error.
//
// The study is backstepping on an exact model with a unit step on joint 2
// (derivation in tuner_test.cc): ISE_2 = ∫e², e = A e^{−k1 t} + B e^{−k2 t},
// A = −(1 + c), B = c, c = k1/(k2 − k1), and the joint-2 torque peaks at
// t = 0 at M22 k1 k2 (M22 = 0.02934, paper Eq. (1)).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "test_util.h"

namespace tune_cli_test {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kM22 = 0.02934;  // paper Eq. (1)

using scaratune_test::CliResult;
using scaratune_test::Lines;
using scaratune_test::Quote;
using scaratune_test::ReadText;
using scaratune_test::Split;

// ISE of joint 2 over [0, T] for a unit step, closed form.
double ClosedFormIse(double k1, double k2, double T) {
  const double c = k1 / (k2 - k1);
  const double A = -(1 + c), B = c;
  const auto I = [T](double a) { return -std::expm1(-a * T) / a; };
  return A * A * I(2 * k1) + B * B * I(2 * k2) + 2 * A * B * I(k1 + k2);
}

class TuneCli : public scaratune_test::CliTest {
 protected:
  std::string Write(const std::string& name, const json& doc) { return CliTest::Write(name, doc.dump(2)); }
};

constexpr double kK2 = 2000.0;
constexpr double kDuration = 0.5;
constexpr double kK1Initial = 20.0;
constexpr double kPeakWeight = 2e-5;

json ExactStudy(const std::string& name, double k1) {
  return {{"name", name},
          {"simulation", {{"duration", kDuration}, {"output_step", 0.01}, {"rtol", 1e-8}, {"atol", 1e-11}}},
          {"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}}})},
          {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}, {"k1", {k1, k1}}, {"k2", {kK2, kK2}}}})}};
}

json TuneStudy() {
  json d = ExactStudy("tune_cli", kK1Initial);
  d["tuning"] = {
      {"parameters", json::array({{{"path", "/controllers/0/k1/1"}, {"lower", 5}, {"upper", 100}, {"scale", "log"}}})},
      {"objective", json::array({{{"metric", "ise"}, {"joint", 2}},
                                 {{"metric", "peak_torque"}, {"joint", 2}, {"weight", kPeakWeight}}})},
      {"optimizer", {{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 12}}},
      {"threads", 2}};
  return d;
}

bool IsFiniteNumber(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

// ---------------------------------------------------------------------------

TEST_F(TuneCli, TuneWritesTheResultFiles) {
  const std::string spec = Write("tune.json", TuneStudy());
  const CliResult r = Run("tune " + Quote(spec) + " --out out");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir_ + "/out/result.json"));
  ASSERT_TRUE(fs::exists(dir_ + "/out/best_spec.json"));
  ASSERT_TRUE(fs::exists(dir_ + "/out/history.csv"));
  const json res = json::parse(ReadText(dir_ + "/out/result.json"));

  for (const char* key : {"name", "optimizer", "termination", "evaluations", "baseline", "best", "history", "wall_time_s"}) {
    EXPECT_TRUE(res.contains(key)) << key;
  }
  EXPECT_EQ(res["name"], "tune_cli");
  EXPECT_EQ(res["optimizer"]["algorithm"], "LN_BOBYQA");
  ASSERT_TRUE(res["termination"]["reason"].is_string());
  EXPECT_FALSE(res["termination"]["reason"].get<std::string>().empty());
  EXPECT_TRUE(res["termination"]["message"].is_string());
  EXPECT_TRUE(IsFiniteNumber(res["wall_time_s"]));
  EXPECT_GE(res["wall_time_s"].get<double>(), 0.0);

  const std::string pointer = "/controllers/0/k1/1";
  for (const char* which : {"baseline", "best"}) {
    SCOPED_TRACE(which);
    const json& rec = res[which];
    for (const char* key : {"parameters", "cost", "objective_terms", "feasible"}) EXPECT_TRUE(rec.contains(key)) << key;
    EXPECT_TRUE(IsFiniteNumber(rec["cost"])) << rec.dump();
    EXPECT_EQ(rec["feasible"], true);
    ASSERT_TRUE(rec["parameters"].contains(pointer)) << rec.dump();
    const double k1 = rec["parameters"][pointer].get<double>();
    EXPECT_GE(k1, 5.0);
    EXPECT_LE(k1, 100.0);
    ASSERT_EQ(rec["objective_terms"].size(), 2u);
    // The terms against the closed form: ISE with the solution at rtol 1e-8
    // (relative error ~rtol), the peak torque at t = 0 where the state is exact (rounding).
    EXPECT_NEAR(rec["objective_terms"][0].get<double>(), ClosedFormIse(k1, kK2, kDuration), 1e-8 * ClosedFormIse(k1, kK2, kDuration));
    EXPECT_NEAR(rec["objective_terms"][1].get<double>(), kPeakWeight * kM22 * k1 * kK2, 1e-12 * kPeakWeight * kM22 * k1 * kK2);
    EXPECT_DOUBLE_EQ(rec["cost"].get<double>(),
                     rec["objective_terms"][0].get<double>() + rec["objective_terms"][1].get<double>());  // the sum, rounded
  }
  EXPECT_EQ(res["baseline"]["parameters"][pointer], kK1Initial);
  EXPECT_LE(res["best"]["cost"].get<double>(), res["baseline"]["cost"].get<double>());

  // History: numbered from 1, best_cost the running minimum (every candidate is feasible), no null.
  const json& history = res["history"];
  ASSERT_TRUE(history.is_array());
  ASSERT_FALSE(history.empty());
  EXPECT_EQ(res["evaluations"].get<std::size_t>(), history.size());
  EXPECT_LE(history.size(), 12u);
  double running = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < history.size(); ++i) {
    SCOPED_TRACE(i);
    ASSERT_TRUE(IsFiniteNumber(history[i]["cost"])) << history[i].dump();
    ASSERT_TRUE(IsFiniteNumber(history[i]["best_cost"])) << history[i].dump();
    EXPECT_EQ(history[i]["evaluation"], i + 1);
    running = std::min(running, history[i]["cost"].get<double>());
    EXPECT_EQ(history[i]["best_cost"].get<double>(), running);
  }
  EXPECT_EQ(res["best"]["cost"].get<double>(), std::min(running, res["baseline"]["cost"].get<double>()));

  // history.csv: the same rows, costs printed with 17 digits (exact round trip).
  const std::vector<std::string> csv = Lines(ReadText(dir_ + "/out/history.csv"));
  ASSERT_EQ(csv.size(), history.size() + 1);
  EXPECT_EQ(csv[0], "evaluation,cost,best_cost,feasible,\"" + pointer + "\"");
  for (std::size_t i = 0; i < history.size(); ++i) {
    const std::vector<std::string> f = Split(csv[i + 1], ',');
    ASSERT_EQ(f.size(), 5u) << csv[i + 1];
    EXPECT_EQ(std::stol(f[0]), static_cast<long>(i + 1));
    EXPECT_EQ(std::stod(f[1]), history[i]["cost"].get<double>());
    EXPECT_EQ(std::stod(f[2]), history[i]["best_cost"].get<double>());
    EXPECT_EQ(f[3], "1");
  }

  // best_spec.json: the input spec with the best value written in. Simulating
  // it gives the best cost by the same code path (CostFromRuns on the same
  // runs; JSON keeps doubles exactly): the same double, as the README says.
  const json best_spec = json::parse(ReadText(dir_ + "/out/best_spec.json"));
  EXPECT_EQ(best_spec["controllers"][0]["k1"][1], res["best"]["parameters"][pointer]);
  EXPECT_EQ(best_spec["controllers"][0]["k1"][0], kK1Initial);
  EXPECT_EQ(best_spec["tuning"], TuneStudy()["tuning"]);
  const CliResult sim = Run("simulate out/best_spec.json --out sim");
  ASSERT_EQ(sim.code, 0) << sim.err;
  const json summary = json::parse(ReadText(dir_ + "/sim/summary.json"));
  ASSERT_TRUE(summary.contains("tuning_cost")) << summary.dump().substr(0, 500);
  const double best_cost = res["best"]["cost"].get<double>();
  EXPECT_EQ(summary["tuning_cost"]["cost"].get<double>(), best_cost);
}

// A study none of whose evaluations is feasible (a peak torque bound no
// gain in the range meets) says so on stderr and in result.json, and exits 3.
TEST_F(TuneCli, AllInfeasibleStudyExitsThreeAndSaysSo) {
  json d = TuneStudy();
  d["tuning"]["constraints"] = json::array({{{"metric", "peak_torque"}, {"joint", 2}, {"max", 1e-6}}});
  d["tuning"]["optimizer"] = {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 6}};
  const std::string spec = Write("infeasible.json", d);
  const CliResult r = Run("tune " + Quote(spec) + " --out out");
  EXPECT_EQ(r.code, 3) << r.err;
  const json res = json::parse(ReadText(dir_ + "/out/result.json"));
  EXPECT_EQ(res["feasible_found"], false);
  EXPECT_EQ(res["best"]["feasible"], false);
  const long n = res["evaluations"].get<long>() + 1;
  EXPECT_NE(r.err.find("error: no feasible point in " + std::to_string(n) + " evaluations"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("least violation "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("peak_torque [N·m] of bs on step, joint 2 = "), std::string::npos) << r.err;

  // Pareto on the same block: no front, exit 3.
  d["pareto"] = {{"objectives", json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "iae"}, {"joint", 2}}})},
                 {"points", 2}};
  d["tuning"].erase("objective");
  const std::string pspec = Write("infeasible_pareto.json", d);
  const CliResult p = Run("pareto " + Quote(pspec) + " --out pout --max-evaluations 3");
  EXPECT_EQ(p.code, 3) << p.err;
  EXPECT_NE(p.err.find("error: no feasible point in "), std::string::npos) << p.err;
  EXPECT_EQ(json::parse(ReadText(dir_ + "/pout/pareto.json"))["feasible_found"], false);
}

// best_gains.csv: pointer, value, bounds, scale and the at-bound flag; the
// progress lines (stderr is not a terminal here) count up to the budget.
TEST_F(TuneCli, TuneWritesBestGainsAndProgressLines) {
  const std::string spec = Write("tune.json", TuneStudy());
  const CliResult r = Run("tune " + Quote(spec) + " --out out");
  ASSERT_EQ(r.code, 0) << r.err;
  const json res = json::parse(ReadText(dir_ + "/out/result.json"));
  EXPECT_EQ(res["feasible_found"], true);
  const std::vector<std::string> csv = Lines(ReadText(dir_ + "/out/best_gains.csv"));
  ASSERT_EQ(csv.size(), 2u);
  EXPECT_EQ(csv[0], "pointer,value,lower,upper,scale,at_bound");
  const std::vector<std::string> f = Split(csv[1], ',');
  ASSERT_EQ(f.size(), 6u) << csv[1];
  EXPECT_EQ(f[0], "\"/controllers/0/k1/1\"");
  EXPECT_EQ(std::stod(f[1]), res["best"]["parameters"]["/controllers/0/k1/1"].get<double>());
  EXPECT_EQ(f[2], "5");
  EXPECT_EQ(f[3], "100");
  EXPECT_EQ(f[4], "log");
  const double u = std::log(std::stod(f[1]) / 5.0) / std::log(20.0);
  EXPECT_EQ(f[5], u <= 0.01 ? "lower" : u >= 0.99 ? "upper" : "");
  // One line per 10 % of the 12-evaluation budget: at 1, 2, ..., each "k/12".
  long last = 0;
  for (const std::string& line : Lines(r.err)) {
    if (line.rfind("[tune] ", 0) != 0) continue;
    const long done = std::stol(line.substr(7));
    EXPECT_GT(done, last) << line;
    last = done;
    EXPECT_NE(line.find("/12 evaluations, main, best feasible cost "), std::string::npos) << line;
  }
  EXPECT_EQ(last, res["evaluations"].get<long>());
}

// Rejected candidates (Md not positive definite) cost failure_cost: a number
// in result.json, never null or NaN.
TEST_F(TuneCli, FailedCandidatesHaveNumericCosts) {
  json d = ExactStudy("tune_fail", 20.0);
  d["controllers"] = json::array({{{"name", "h"}, {"type", "hybrid"}, {"T_C", 0.02},
                                   {"backstepping", {{"k1", {20, 20}}, {"k2", {400, 400}}}}}});
  d["simulation"]["duration"] = 0.05;
  d["tuning"] = {{"parameters", json::array({{{"path", "/controllers/0/pch/a/1"}, {"lower", -0.01}, {"upper", 0.01}}})},
                 {"objective", json::array({{{"metric", "ise"}, {"joint", "sum"}}})},
                 {"optimizer", {{"algorithm", "GN_DIRECT_L"}, {"max_evaluations", 9}}},
                 {"failure_cost", 500.0}};
  const std::string spec = Write("fail.json", d);
  const CliResult r = Run("tune " + Quote(spec) + " --out out");
  ASSERT_EQ(r.code, 0) << r.err;
  const json res = json::parse(ReadText(dir_ + "/out/result.json"));
  int failed = 0;
  for (const json& h : res["history"]) {
    ASSERT_TRUE(IsFiniteNumber(h["cost"])) << h.dump();
    ASSERT_TRUE(IsFiniteNumber(h["best_cost"])) << h.dump();
    if (h["cost"].get<double>() == 500.0) {
      ++failed;
      EXPECT_NE(h.value("failure", std::string()).find("positive definite"), std::string::npos) << h.dump();
    }
  }
  EXPECT_EQ(res["failed_evaluations"], json({{"total", failed}, {"rejected", failed}}));
  EXPECT_NE(r.out.find(std::to_string(failed) + " failed evaluations (rejected " + std::to_string(failed) + ")"),
            std::string::npos)
      << r.out;
  EXPECT_GT(failed, 0) << "DIRECT samples a2 = ±0.0067, outside |a2| < 2.236e-3";
  EXPECT_TRUE(IsFiniteNumber(res["best"]["cost"]));
  EXPECT_EQ(res["best"]["feasible"], true);
  EXPECT_LT(res["best"]["cost"].get<double>(), 500.0);
}

// ---------------------------------------------------------------------------
// Input errors: exit 2, one line naming the file and the pointer, no --out folder.

json Op(const std::string& op, const std::string& path, const json& value = json()) {
  json o = {{"op", op}, {"path", path}};
  if (op != "remove") o["value"] = value;
  return o;
}

struct ErrorCase {
  std::string name;
  json patch;
  std::string pointer;
};

std::vector<ErrorCase> TuningErrorCases() {
  const std::string p0 = "/tuning/parameters/0";
  const json ceres = {{"library", "ceres"}, {"max_iterations", 5}};
  const json constraint = json::array({json::object({{"metric", "ise"}, {"max", 1}})});
  return {
      {"string_pointer", json::array({Op("replace", p0 + "/path", "/controllers/0/name")}), p0 + "/path"},
      {"missing_pointer", json::array({Op("replace", p0 + "/path", "/nope")}), p0 + "/path"},
      {"object_pointer", json::array({Op("replace", p0 + "/path", "/controllers/0/k1")}), p0 + "/path"},
      {"empty_bounds", json::array({Op("replace", p0 + "/lower", 30), Op("replace", p0 + "/upper", 30)}), p0 + "/upper"},
      {"inverted_bounds", json::array({Op("replace", p0 + "/lower", 100), Op("replace", p0 + "/upper", 5)}), p0 + "/upper"},
      {"initial_outside", json::array({Op("replace", p0 + "/lower", 25)}), p0 + "/path"},
      {"log_lower_zero", json::array({Op("replace", p0 + "/lower", 0)}), p0 + "/lower"},
      {"log_lower_negative", json::array({Op("replace", p0 + "/lower", -5)}), p0 + "/lower"},
      {"unknown_key_tuning", json::array({Op("add", "/tuning/iterations", 5)}), "/tuning/iterations"},
      {"unknown_key_parameter", json::array({Op("add", p0 + "/initial", 10)}), p0 + "/initial"},
      {"unknown_key_objective", json::array({Op("add", "/tuning/objective/1/weigth", 1)}), "/tuning/objective/1/weigth"},
      {"unknown_key_optimizer", json::array({Op("add", "/tuning/optimizer/tolerance", 1e-6)}), "/tuning/optimizer/tolerance"},
      {"unknown_key_ceres", json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/optimizer/seed", 1)}),
       "/tuning/optimizer/seed"},
      {"bad_algorithm", json::array({Op("replace", "/tuning/optimizer/algorithm", "BOBYQA")}), "/tuning/optimizer/algorithm"},
      {"gradient_algorithm", json::array({Op("replace", "/tuning/optimizer/algorithm", "LD_SLSQP"),
                                          Op("add", "/tuning/objective/-", {{"metric", "torque_reversals"}})}),
       "/tuning/objective/2/metric"},
      {"gradient_algorithm_not_taken", json::array({Op("replace", "/tuning/optimizer/algorithm", "GD_MLSL")}),
       "/tuning/optimizer/algorithm"},
      {"max_evaluations_string", json::array({Op("replace", "/tuning/optimizer/max_evaluations", "100")}),
       "/tuning/optimizer/max_evaluations"},
      {"max_evaluations_fraction", json::array({Op("replace", "/tuning/optimizer/max_evaluations", 10.5)}),
       "/tuning/optimizer/max_evaluations"},
      {"max_evaluations_negative", json::array({Op("replace", "/tuning/optimizer/max_evaluations", -1)}),
       "/tuning/optimizer/max_evaluations"},
      {"ceres_outside_controller",
       json::array({Op("replace", "/tuning/optimizer", ceres),
                    Op("replace", p0, json::object({{"path", "/plant/inertia_scale"}, {"lower", 0.5}, {"upper", 2}}))}),
       p0 + "/path"},
      {"ceres_constraints", json::array({Op("replace", "/tuning/optimizer", ceres), Op("add", "/tuning/constraints", constraint)}),
       "/tuning/constraints"},
  };
}

TEST_F(TuneCli, EveryTuningInputErrorExitsTwoNamesThePointerAndWritesNothing) {
  // Earlier results in an existing --out folder stay as they are.
  fs::create_directories(dir_ + "/existing");
  scaratune_test::WriteText(dir_ + "/existing/result.json", "{\"earlier\": true}\n");
  scaratune_test::WriteText(dir_ + "/existing/history.csv", "evaluation,cost\n1,2\n");
  for (const ErrorCase& c : TuningErrorCases()) {
    SCOPED_TRACE(c.name);
    const std::string spec = Write(c.name + ".json", TuneStudy().patch(c.patch));
    const std::string out = dir_ + "/out_" + c.name;
    for (const std::string& command : {"tune " + Quote(spec) + " --out " + Quote(out), "tune " + Quote(spec) + " --out existing",
                                       "validate " + Quote(spec)}) {
      SCOPED_TRACE(command);
      const std::map<std::string, std::string> before = scaratune_test::Snapshot(dir_);
      const CliResult r = Run(command);
      EXPECT_EQ(r.code, 2) << command << "\n" << r.err;
      const std::vector<std::string> lines = Lines(r.err);
      ASSERT_EQ(lines.size(), 1u) << r.err;
      EXPECT_EQ(lines[0].find("error: " + spec + ": " + c.pointer + ": "), 0u) << "expected " << c.pointer << " in: " << lines[0];
      EXPECT_TRUE(r.out.empty()) << r.out;
      EXPECT_EQ(scaratune_test::Snapshot(dir_), before) << "the test folder changed";
    }
    EXPECT_FALSE(fs::exists(out)) << "the output folder was created for a rejected study";
  }
}

TEST_F(TuneCli, TuneWithoutATuningBlockExitsTwo) {
  const std::string spec = Write("plain.json", ExactStudy("plain", 20.0));
  const CliResult r = Run("tune " + Quote(spec) + " --out out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/tuning"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ + "/out"));
}

// ---------------------------------------------------------------------------
// compare

TEST_F(TuneCli, CompareShowsBothStudiesAndWritesTheDifferences) {
  const std::string a = Write("a.json", ExactStudy("cmp_a", 20.0));
  const std::string b = Write("b.json", ExactStudy("cmp_b", 40.0));
  const CliResult r = Run("compare " + Quote(a) + " " + Quote(b) + " --out cmp");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("A = a.json (study cmp_a"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("B = b.json (study cmp_b"), std::string::npos) << r.out;

  ASSERT_TRUE(fs::exists(dir_ + "/cmp/compare.json"));
  const json cmp = json::parse(ReadText(dir_ + "/cmp/compare.json"));
  EXPECT_EQ(cmp["a"]["name"], "cmp_a");
  EXPECT_EQ(cmp["b"]["name"], "cmp_b");
  ASSERT_EQ(cmp["runs"].size(), 1u);
  const json& run = cmp["runs"][0];
  EXPECT_EQ(run["scenario"], "step");
  EXPECT_EQ(run["controller_a"], "bs");
  EXPECT_EQ(run["controller_b"], "bs");
  const json& m = run["metrics"];
  for (const char* name : {"ise", "iae", "peak_torque", "max_abs_error"}) {
    for (const char* joint : {"joint_1", "joint_2"}) {
      SCOPED_TRACE(std::string(name) + " " + joint);
      ASSERT_TRUE(m.contains(name) && m[name].contains(joint)) << m.dump().substr(0, 400);
      const json& e = m[name][joint];
      ASSERT_TRUE(IsFiniteNumber(e["a"]) && IsFiniteNumber(e["b"]) && IsFiniteNumber(e["diff"])) << e.dump();
      EXPECT_EQ(e["diff"].get<double>(), e["b"].get<double>() - e["a"].get<double>());
    }
  }
  // The values against the closed form (rtol 1e-8 solution: ~1e-8 relative).
  const json& ise2 = m["ise"]["joint_2"];
  EXPECT_NEAR(ise2["a"].get<double>(), ClosedFormIse(20.0, kK2, kDuration), 1e-8 * ClosedFormIse(20.0, kK2, kDuration));
  EXPECT_NEAR(ise2["b"].get<double>(), ClosedFormIse(40.0, kK2, kDuration), 1e-8 * ClosedFormIse(40.0, kK2, kDuration));
  // Peak torque at t = 0, rounding only.
  EXPECT_NEAR(m["peak_torque"]["joint_2"]["a"].get<double>(), kM22 * 20.0 * kK2, 1e-12 * kM22 * 20.0 * kK2);
  EXPECT_NEAR(m["peak_torque"]["joint_2"]["b"].get<double>(), kM22 * 40.0 * kK2, 1e-12 * kM22 * 40.0 * kK2);
  // Joint 1 is at rest in both (only rounding moves it).
  EXPECT_LT(m["max_abs_error"]["joint_1"]["a"].get<double>(), 1e-12);
  ASSERT_TRUE(m.contains("control_energy"));
  EXPECT_EQ(m["control_energy"]["diff"].get<double>(),
            m["control_energy"]["b"].get<double>() - m["control_energy"]["a"].get<double>());

  // The console table shows A and B side by side for each metric and joint.
  char a_text[40], b_text[40];
  std::snprintf(a_text, sizeof(a_text), "%.6g", ise2["a"].get<double>());
  std::snprintf(b_text, sizeof(b_text), "%.6g", ise2["b"].get<double>());
  bool row = false;
  for (const std::string& line : Lines(r.out)) {
    const std::vector<std::string> cols = [&] {
      std::vector<std::string> c;
      std::istringstream in(line);
      for (std::string w; in >> w;) c.push_back(w);
      return c;
    }();
    if (cols.size() >= 8 && cols[0] == "ise" && cols[1] == "[rad²·s]" && cols[2] == "2") {
      // A, B, B − A and the relative change in percent.
      char rel[40];
      std::snprintf(rel, sizeof(rel), "%+.3g", 100.0 * (ise2["b"].get<double>() - ise2["a"].get<double>()) /
                                                   ise2["a"].get<double>());
      row = cols[3] == a_text && cols[4] == b_text && cols[6] == rel && cols[7] == "%";
    }
    if (row) break;
  }
  EXPECT_TRUE(row) << "no row \"ise [rad²·s] 2 " << a_text << " " << b_text << " ... %\" in:\n" << r.out;

  // The same metrics as `simulate` of each study.
  ASSERT_EQ(Run("simulate " + Quote(a) + " --out sim_a").code, 0);
  const json sa = json::parse(ReadText(dir_ + "/sim_a/summary.json"));
  EXPECT_EQ(sa["runs"][0]["metrics"]["joints"][1]["ise"], ise2["a"]);
}

// Both sides labelled by what they are: the file names by default (the
// distinct path ends when the names are the same), or --label; q and tau
// overlays of both sides; both tuning costs on the console.
TEST_F(TuneCli, CompareLabelsTheSidesAndOverlaysAnglesAndTorques) {
  fs::create_directories(dir_ + "/one");
  fs::create_directories(dir_ + "/two");
  json a = TuneStudy();
  a["name"] = "same";
  json b = a;
  b["controllers"][0]["k1"] = {40, 40};
  Write("one/study.json", a);
  Write("two/study.json", b);
  const scaratune_test::ScopedEnvironment figures("SCARATUNE_FIGURES", "on");  // the suite runs without (CMakeLists.txt)
  const CliResult r = Run("compare one/study.json two/study.json --out cmp");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("A = one/study.json (study same"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("B = two/study.json (study same"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; tuning cost "), std::string::npos) << r.out;
  const json cmp = json::parse(ReadText(dir_ + "/cmp/compare.json"));
  EXPECT_EQ(cmp["a"]["label"], "one/study.json");
  EXPECT_EQ(cmp["b"]["label"], "two/study.json");
  ASSERT_TRUE(cmp["a"].contains("tuning_cost") && cmp["b"].contains("tuning_cost"));
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* f : {"step__bs_q1.png", "step__bs_q2.png", "step__bs_tau1.png", "step__bs_tau2.png"}) {
      EXPECT_TRUE(fs::exists(dir_ + "/cmp/" + f)) << f;
    }
    EXPECT_FALSE(fs::exists(dir_ + "/cmp/step__bs_e1.png"));  // a step: the error is q − 1, already in q
  }
  const CliResult labelled = Run("compare one/study.json two/study.json --label A=paper --label B=tuned");
  ASSERT_EQ(labelled.code, 0) << labelled.err;
  EXPECT_NE(labelled.out.find("A = paper (study same"), std::string::npos) << labelled.out;
  EXPECT_NE(labelled.out.find("B = tuned (study same"), std::string::npos) << labelled.out;
  EXPECT_EQ(Run("compare one/study.json two/study.json --label A=x --label B=x").code, 2);
  EXPECT_EQ(Run("compare one/study.json two/study.json --label C=x").code, 2);
}

TEST_F(TuneCli, CompareWithoutOutWritesNothing) {
  const std::string a = Write("a.json", ExactStudy("cmp_a", 20.0));
  const std::string b = Write("b.json", ExactStudy("cmp_b", 40.0));
  const CliResult r = Run("compare " + Quote(a) + " " + Quote(b));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("cmp_b"), std::string::npos);
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"a.json", "b.json"}));
}

TEST_F(TuneCli, CompareOfABadStudyExitsTwoAndWritesNothing) {
  const std::string a = Write("a.json", ExactStudy("cmp_a", 20.0));
  json bad = ExactStudy("cmp_b", 40.0);
  bad["controllers"][0]["k1"] = {40, -1};
  const std::string b = Write("bad.json", bad);
  const CliResult r = Run("compare " + Quote(a) + " " + Quote(b) + " --out cmp");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/controllers/0/k1/1"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ + "/cmp"));
  // No shared scenario: an input error too.
  json other = ExactStudy("cmp_c", 40.0);
  other["scenarios"][0]["name"] = "other";
  const std::string c = Write("c.json", other);
  const CliResult rc = Run("compare " + Quote(a) + " " + Quote(c) + " --out cmp");
  EXPECT_EQ(rc.code, 2) << rc.err;
  EXPECT_NE(rc.err.find("/scenarios"), std::string::npos) << rc.err;
  EXPECT_FALSE(fs::exists(dir_ + "/cmp"));
}

}  // namespace tune_cli_test
